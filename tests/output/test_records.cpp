// Records declared once (output/record.hpp): output::HistoryRow and app::RunState list every member
// in their for_each_field, and that list drives history.csv, the checkpoint and the state copies.
// These tests fail when a member is added to a record but not to its list (the member count),
// when a listed field is lost or mixed up on the way (every field carries a value of its own
// through history.csv, a checkpoint and copy_run_state), and when the checkpoint layout drifts
// from layout version 2 (dataset names, types and shapes, and a file written dataset by dataset
// as version 2 describes it still reads back; one of layout 1, without a preconditioner basis, is
// refused).
#include <doctest/doctest.h>
#include <hdf5.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "../support/files.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/core/error.hpp"
#include "lpm/output/checkpoint.hpp"
#include "lpm/output/h5_archive.hpp"
#include "lpm/output/history.hpp"
#include "lpm/output/record.hpp"

namespace fs = std::filesystem;
using lpm::app::RunState;
using lpm::output::HistoryRow;

namespace {

template <class F>
using FieldType = typename std::decay_t<F>::value_type;

// Gives every value of a record a value of its own: integers 1, 2, 3, ... (int64 fields offset
// by 2^40, beyond int), doubles 1/2, 1/3, 1/4, ... (no two alike, none exact in decimal), flags
// true. Vectors of doubles get `per_group` values per group (HistoryRow) or `dofs` (RunState).
struct Filler {
  int next_int = 1;
  double next_double_index = 2;
  std::size_t groups = 2, dofs = 9, rows = 3, bond_ends = 6;

  double next_double() { return 1.0 / next_double_index++; }

  template <class Record>
  void fill(Record& record) {
    Record::for_each_field([&](const auto& field) {
      using T = FieldType<decltype(field)>;
      auto& value = record.*field.member;
      if constexpr (std::is_same_v<T, bool>) {
        value = true;
      } else if constexpr (std::is_same_v<T, int>) {
        value = next_int++;
      } else if constexpr (std::is_same_v<T, std::int64_t>) {
        value = (std::int64_t{1} << 40) + next_int++;
      } else if constexpr (std::is_same_v<T, double>) {
        value = next_double();
      } else if constexpr (std::is_same_v<T, std::vector<double>>) {
        const std::size_t n =
            std::is_same_v<Record, HistoryRow> ? field.columns.size() * groups : dofs;
        value.clear();
        for (std::size_t k = 0; k < n; ++k) value.push_back(next_double());
      } else if constexpr (lpm::output::kIsStdArray<T>) {
        for (auto& v : value) v = next_int++;
      } else if constexpr (std::is_same_v<T, std::vector<HistoryRow>>) {
        value.resize(rows);
        for (auto& row : value) fill(row);
      } else if constexpr (std::is_same_v<T, lpm::solver::PreconditionerBasis>) {
        // A damaged basis (every array in use): flags of their own, `bond_ends` bond states.
        value.kind = lpm::solver::PreconditionerBasis::damaged;
        value.first_cg = next_int++;
        value.excess_cg = (std::int64_t{1} << 40) + next_int++;
        value.constrained.clear();
        value.displacement.clear();
        value.bond_state.clear();
        for (std::size_t k = 0; k < dofs; ++k) {
          value.constrained.push_back(static_cast<std::uint8_t>(k % 3 == 1));
          value.displacement.push_back(next_double());
        }
        for (std::size_t b = 0; b < bond_ends; ++b)
          value.bond_state.push_back(static_cast<std::uint8_t>(b % 2));
      } else {
        static_assert(lpm::output::kUnhandledFieldType<T>);
      }
    });
  }
};

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Every listed field equal, bit for bit; the names of the fields that differ otherwise.
template <class Record>
std::string differences(const Record& a, const Record& b) {
  std::string out;
  Record::for_each_field([&](const auto& field) {
    using T = FieldType<decltype(field)>;
    const auto& x = a.*field.member;
    const auto& y = b.*field.member;
    bool same = true;
    if constexpr (std::is_same_v<T, double>) {
      same = same_bits(x, y);
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      same = x.size() == y.size();
      for (std::size_t k = 0; same && k < x.size(); ++k) same = same_bits(x[k], y[k]);
    } else if constexpr (std::is_same_v<T, std::vector<HistoryRow>>) {
      same = x.size() == y.size();
      for (std::size_t r = 0; same && r < x.size(); ++r) same = differences(x[r], y[r]).empty();
    } else if constexpr (std::is_same_v<T, lpm::solver::PreconditionerBasis>) {
      same = x.kind == y.kind && x.first_cg == y.first_cg && x.excess_cg == y.excess_cg &&
             x.constrained == y.constrained && x.bond_state == y.bond_state &&
             x.displacement.size() == y.displacement.size();
      for (std::size_t k = 0; same && k < x.displacement.size(); ++k)
        same = same_bits(x.displacement[k], y.displacement[k]);
    } else {
      same = x == y;
    }
    if (!same) out += std::string(out.empty() ? "" : ", ") + std::string(field.name);
  });
  return out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  return cells;
}

// What layout version 2 stores (output/checkpoint.hpp): dataset -> type class, element size and
// dataspace (S scalar, A 1-D array).
const std::map<std::string, std::string>& layout_v2() {
  static const std::map<std::string, std::string> layout = {
      {"kind", "string S"},
      {"layout_version", "int8 S"},
      {"identity/version", "string S"},
      {"identity/title", "string S"},
      {"identity/config", "string S"},
      {"identity/scene_json", "string S"},
      {"identity/scene_hash", "uint8 A"},
      {"identity/model_fingerprint", "uint8 A"},
      {"identity/critical_hash", "uint8 A"},
      {"identity/particles", "int8 S"},
      {"identity/bond_ends", "int8 S"},
      {"identity/increments", "int8 S"},
      {"identity/groups", "string S"},
      {"state/increment", "int8 S"},
      {"state/lambda", "float8 S"},
      {"state/lambda_before", "float8 S"},
      {"state/cut_level", "int8 S"},
      {"state/external_work", "float8 S"},
      {"state/released_energy", "float8 S"},
      {"state/total_iterations", "int8 S"},
      {"state/wall_seconds", "float8 S"},
      {"state/finished", "int8 S"},
      {"state/displacement", "float8 A"},
      {"state/displacement_before", "float8 A"},
      {"bonds/state", "uint1 A"},
      {"history/rows", "int8 S"},
      {"history/increment", "int8 A"},
      {"history/load_factor", "float8 A"},
      {"history/group_values", "float8 A"},
      {"history/strain_energy", "float8 A"},
      {"history/broken_bonds", "int8 A"},
      {"history/bonds_broken_in_row", "int8 A"},
      {"history/iterations", "int8 A"},
      {"history/residual", "float8 A"},
      {"history/external_work", "float8 A"},
      {"history/released_energy", "float8 A"},
      {"history/relaxation_loss", "float8 A"},
      {"history/broken_by_group", "int8 A"},
      {"history/wall_seconds", "float8 A"},
      {"preconditioner/kind", "int8 S"},
      {"preconditioner/first_cg", "int8 S"},
      {"preconditioner/excess_cg", "int8 S"},
      {"preconditioner/constrained", "uint1 A"},
      {"preconditioner/displacement", "float8 A"},
      {"preconditioner/bond_state", "uint1 A"},
      {"vtk/times", "float8 A"},
      {"vtk/files", "string S"},
  };
  return layout;
}

std::string describe_dataset(hid_t file, const std::string& name) {
  const hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (d < 0) return "missing";
  const hid_t type = H5Dget_type(d);
  const hid_t space = H5Dget_space(d);
  std::string kind;
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      kind = H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int";
      break;
    case H5T_FLOAT:
      kind = "float";
      break;
    case H5T_STRING:
      kind = "string";
      break;
    default:
      kind = "other";
  }
  if (kind != "string") kind += std::to_string(H5Tget_size(type));
  const auto extent = H5Sget_simple_extent_type(space);
  kind += extent == H5S_SCALAR ? " S" : (H5Sget_simple_extent_ndims(space) == 1 ? " A" : " ?");
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(d);
  return kind;
}

lpm::output::ModelIdentity identity_for(std::size_t particles, std::size_t groups) {
  lpm::output::ModelIdentity id;
  id.version = LPM_VERSION;
  id.title = "records";
  id.config = "records.json";
  id.scene_json = "{}";
  id.scene_hash = lpm::output::xxh64(id.scene_json.data(), id.scene_json.size());
  id.particles = static_cast<std::int64_t>(particles);
  id.bond_ends = 6;
  id.increments = 1000;
  for (std::size_t g = 0; g < groups; ++g) id.groups.push_back("g" + std::to_string(g));
  return id;
}

// A record with a member its list forgot.
struct Forgetful {
  int listed = 0;
  double forgotten = 0;
  template <class F>
  static constexpr void for_each_field(F&& f) {
    f(lpm::output::Field<Forgetful, int>{"listed", &Forgetful::listed});
  }
};

}  // namespace

TEST_CASE("records: every member of HistoryRow and RunState is in its field list") {
  CHECK(lpm::output::aggregate_arity<HistoryRow>() == 13);
  CHECK(lpm::output::field_count<HistoryRow>() == lpm::output::aggregate_arity<HistoryRow>());
  CHECK(lpm::output::aggregate_arity<RunState>() == 13);
  CHECK(lpm::output::field_count<RunState>() == lpm::output::aggregate_arity<RunState>());
  // The count sees a forgotten member (the static_asserts next to the records use it).
  CHECK(lpm::output::aggregate_arity<Forgetful>() == 2);
  CHECK(lpm::output::field_count<Forgetful>() == 1);
}

TEST_CASE("records: every HistoryRow field reaches its own history.csv columns") {
  Filler filler;
  HistoryRow row;
  filler.fill(row);
  const std::vector<std::string> groups{"left", "right"};
  const auto header = lpm::output::history_header(groups);
  const auto line = lpm::output::history_line(row);
  REQUIRE(header.back() == '\n');
  REQUIRE(line.back() == '\n');
  const auto names = split(header.substr(0, header.size() - 1));
  const auto cells = split(line.substr(0, line.size() - 1));
  REQUIRE(names.size() == cells.size());
  std::map<std::string, std::string> cell_of;
  for (std::size_t k = 0; k < names.size(); ++k) cell_of[names[k]] = cells[k];
  CHECK(cell_of.size() == names.size());  // no column name twice

  std::size_t columns = 0;
  HistoryRow::for_each_field([&](const auto& field) {
    using T = FieldType<decltype(field)>;
    const auto& value = row.*field.member;
    auto check_cell = [&](const std::string& name, auto v) {
      ++columns;
      INFO("column " << name);
      REQUIRE(cell_of.count(name) == 1);
      const std::string& text = cell_of[name];
      if constexpr (std::is_integral_v<decltype(v)>) {
        CHECK(text == std::to_string(v));
      } else {
        const double parsed = std::strtod(text.c_str(), nullptr);
        switch (field.csv) {
          case lpm::output::CsvFormat::exact:
            CHECK(same_bits(parsed, v));  // %.17g round-trips
            break;
          case lpm::output::CsvFormat::scientific:
            CHECK(parsed == doctest::Approx(v).epsilon(1e-6));
            break;
          case lpm::output::CsvFormat::fixed3:
            CHECK(std::abs(parsed - v) <= 5e-4 + 1e-12);
            break;
        }
      }
    };
    if constexpr (std::is_arithmetic_v<T>) {
      check_cell(std::string(field.name), value);
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      std::size_t k = 0;
      for (const auto& g : groups)
        for (const auto suffix : field.columns) check_cell(g + std::string(suffix), value[k++]);
      CHECK(k == value.size());
    } else {
      REQUIRE(field.columns.size() == value.size());
      for (std::size_t k = 0; k < value.size(); ++k)
        check_cell(std::string(field.columns[k]), value[k]);
    }
  });
  CHECK(columns == names.size());

  // The columns and formats of layout 1, as docs/cli.md lists them.
  CHECK(header ==
        "increment,load_factor,left_ux,left_uy,left_uz,left_fx,left_fy,left_fz,right_ux,right_uy,"
        "right_uz,right_fx,right_fy,right_fz,strain_energy,broken_bonds,bonds_broken_in_row,"
        "iterations,residual,external_work,released_energy,relaxation_loss,broken_fibre,"
        "broken_matrix,broken_shear,broken_interface,wall_seconds\n");
  HistoryRow plain;
  plain.increment = 3;
  plain.load_factor = 0.1;
  plain.add_group({1, 2, 3}, {4, 5, 6});
  plain.residual = 1.0 / 3;
  plain.wall_seconds = 2.0 / 3;
  plain.broken_by_group = {1, 2, 3, 4};
  CHECK(lpm::output::history_line(plain) ==
        "3,0.10000000000000001,1,2,3,4,5,6,0,0,0,0,3.333333e-01,0,0,0,1,2,3,4,0.667\n");
  CHECK(plain.displacement(0, 2) == 3);
  CHECK(plain.force(0, 0) == 4);
}

TEST_CASE("records: every RunState and HistoryRow field round-trips a checkpoint bit for bit") {
  const auto dir = lpm::test::scratch_dir("records", std::to_string(__LINE__));
  Filler filler;
  RunState s;
  filler.fill(s);
  REQUIRE(s.history.size() == 3);
  REQUIRE(s.finished);
  const auto id = identity_for(filler.dofs / 3, filler.groups);
  const std::vector<std::uint8_t> bonds{0, 1, 1, 0, 0, 1};
  const auto path = dir / "checkpoint.h5";
  const double wall = 1.0 / 7;  // written for state/wall_seconds instead of s.wall_offset
  lpm::output::write_checkpoint(path, id, s, wall, bonds, {{2, "snapshot_000002.vtu"}});
  const auto c = lpm::output::read_checkpoint(path);
  auto expected = s;
  expected.wall_offset = wall;
  CHECK(differences(c.state, expected) == "");
  for (std::size_t r = 0; r < s.history.size(); ++r)
    CHECK(differences(c.state.history[r], s.history[r]) == "");
  CHECK(c.bond_state == bonds);

  // The file has exactly the datasets of layout 2, of the same types and shapes.
  std::vector<std::string> names;
  {
    const lpm::output::H5Reader reader(path);
    names = reader.names();
    CHECK(reader.get_f64("history/group_values").size() == 3 * 6 * filler.groups);
    CHECK(reader.get_i64("history/broken_by_group").size() == 3 * 4);
  }
  CHECK(names.size() == layout_v2().size());
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);
  for (const auto& name : names) {
    INFO("dataset " << name);
    CHECK(layout_v2().count(name) == 1);
    if (layout_v2().count(name) == 1) CHECK(describe_dataset(file, name) == layout_v2().at(name));
  }
  H5Fclose(file);
}

namespace {
// A checkpoint written dataset by dataset as layout 2 describes it (`layout_version` as given;
// without the preconditioner/ datasets if !with_basis), for 2 particles and 6 bond ends.
void write_by_hand(const fs::path& path, const lpm::output::ModelIdentity& id,
                   std::int64_t layout_version, bool with_basis) {
  {
    lpm::output::H5Writer out(path);
    out.put_string("kind", "lpm-dr run checkpoint");
    out.put_scalar("layout_version", layout_version);
    out.put_string("identity/version", id.version);
    out.put_string("identity/title", id.title);
    out.put_string("identity/config", id.config);
    out.put_string("identity/scene_json", id.scene_json);
    const std::uint64_t hashes[3] = {id.scene_hash, 11, 12};
    out.put("identity/scene_hash", std::span<const std::uint64_t>(hashes, 1));
    out.put("identity/model_fingerprint", std::span<const std::uint64_t>(hashes + 1, 1));
    out.put("identity/critical_hash", std::span<const std::uint64_t>(hashes + 2, 1));
    out.put_scalar("identity/particles", id.particles);
    out.put_scalar("identity/bond_ends", id.bond_ends);
    out.put_scalar("identity/increments", id.increments);
    out.put_string("identity/groups", "g0");
    out.put_scalar("state/increment", std::int64_t{5});
    out.put_scalar("state/lambda", 0.5);
    out.put_scalar("state/lambda_before", 0.25);
    out.put_scalar("state/cut_level", std::int64_t{2});
    out.put_scalar("state/external_work", 1.5);
    out.put_scalar("state/released_energy", 0.125);
    out.put_scalar("state/total_iterations", std::int64_t{77});
    out.put_scalar("state/wall_seconds", 9.5);
    out.put_scalar("state/finished", std::int64_t{1});
    const std::vector<double> u{1, 2, 3, 4, 5, 6}, before{-1, -2, -3, -4, -5, -6};
    out.put("state/displacement", std::span<const double>(u));
    out.put("state/displacement_before", std::span<const double>(before));
    const std::vector<std::uint8_t> bonds(6, 0);
    out.put("bonds/state", std::span<const std::uint8_t>(bonds));
    out.put_scalar("history/rows", std::int64_t{2});
    auto put_i = [&](const char* name, std::vector<std::int64_t> v) {
      out.put(std::string("history/") + name, std::span<const std::int64_t>(v));
    };
    auto put_f = [&](const char* name, std::vector<double> v) {
      out.put(std::string("history/") + name, std::span<const double>(v));
    };
    put_i("increment", {3, 4});
    put_f("load_factor", {0.3, 0.4});
    put_f("group_values", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
    put_f("strain_energy", {0.01, 0.02});
    put_i("broken_bonds", {5, 6});
    put_i("bonds_broken_in_row", {0, 1});
    put_i("iterations", {10, 20});
    put_f("residual", {1e-7, 2e-7});
    put_f("external_work", {0.1, 0.2});
    put_f("released_energy", {0.001, 0.002});
    put_f("relaxation_loss", {-1e-9, -2e-9});
    put_i("broken_by_group", {1, 2, 3, 4, 5, 6, 7, 8});
    put_f("wall_seconds", {0.5, 0.75});
    if (with_basis) {
      out.put_scalar("preconditioner/kind", std::int64_t{2});
      out.put_scalar("preconditioner/first_cg", std::int64_t{7});
      out.put_scalar("preconditioner/excess_cg", std::int64_t{123});
      const std::vector<std::uint8_t> constrained{1, 1, 1, 0, 0, 0}, states{0, 0, 1, 1, 0, 0};
      const std::vector<double> at{0.5, 1, 1.5, 2, 2.5, 3};
      out.put("preconditioner/constrained", std::span<const std::uint8_t>(constrained));
      out.put("preconditioner/displacement", std::span<const double>(at));
      out.put("preconditioner/bond_state", std::span<const std::uint8_t>(states));
    }
    out.put("vtk/times", std::span<const double>());
    out.put_string("vtk/files", "");
    out.commit();
  }
}
}  // namespace

TEST_CASE("records: a layout 1 checkpoint (no preconditioner basis) is refused, saying why") {
  const auto dir = lpm::test::scratch_dir("records", std::to_string(__LINE__));
  const auto path = dir / "v1.h5";
  write_by_hand(path, identity_for(2, 1), 1, /*with_basis=*/false);
  std::string message;
  try {
    (void)lpm::output::read_checkpoint(path);
  } catch (const lpm::InputError& e) {
    message = e.what();
  }
  CHECK(message.find("layout version 1 is not supported (this lpm-dr reads 2") !=
        std::string::npos);
  CHECK(message.find("preconditioner basis") != std::string::npos);
}

TEST_CASE("records: a checkpoint written dataset by dataset as layout 2 describes still reads") {
  // What lpm-dr wrote before the records were declared once (and writes now): per-field datasets.
  const auto dir = lpm::test::scratch_dir("records", std::to_string(__LINE__));
  const auto id = identity_for(2, 1);
  const auto path = dir / "v2.h5";
  write_by_hand(path, id, 2, /*with_basis=*/true);
  const auto c = lpm::output::read_checkpoint(path);
  CHECK(c.state.preconditioner.kind == lpm::solver::PreconditionerBasis::damaged);
  CHECK(c.state.preconditioner.first_cg == 7);
  CHECK(c.state.preconditioner.excess_cg == 123);
  CHECK(c.state.preconditioner.constrained == std::vector<std::uint8_t>{1, 1, 1, 0, 0, 0});
  CHECK(c.state.preconditioner.displacement == std::vector<double>{0.5, 1, 1.5, 2, 2.5, 3});
  CHECK(c.state.preconditioner.bond_state == std::vector<std::uint8_t>{0, 0, 1, 1, 0, 0});
  const auto& s = c.state;
  CHECK(s.increment == 5);
  CHECK(s.lambda == 0.5);
  CHECK(s.lambda_before == 0.25);
  CHECK(s.cut_level == 2);
  CHECK(s.external_work == 1.5);
  CHECK(s.released_energy == 0.125);
  CHECK(s.total_iterations == 77);
  CHECK(s.wall_offset == 9.5);
  CHECK(s.finished);
  CHECK(s.displacement == std::vector<double>{1, 2, 3, 4, 5, 6});
  CHECK(s.displacement_before == std::vector<double>{-1, -2, -3, -4, -5, -6});
  REQUIRE(s.history.size() == 2);
  const auto& h = s.history[1];
  CHECK(h.increment == 4);
  CHECK(h.load_factor == 0.4);
  CHECK(h.group_values == std::vector<double>{7, 8, 9, 10, 11, 12});
  CHECK(h.displacement(0, 1) == 8);
  CHECK(h.force(0, 2) == 12);
  CHECK(h.strain_energy == 0.02);
  CHECK(h.broken_bonds == 6);
  CHECK(h.bonds_broken_in_row == 1);
  CHECK(h.iterations == 20);
  CHECK(h.residual == 2e-7);
  CHECK(h.external_work == 0.2);
  CHECK(h.released_energy == 0.002);
  CHECK(h.relaxation_loss == -2e-9);
  CHECK(h.broken_by_group == std::array<std::int64_t, 4>{5, 6, 7, 8});
  CHECK(h.wall_seconds == 0.75);
  CHECK(s.history[0].increment == 3);
  CHECK(s.history[0].broken_by_group == std::array<std::int64_t, 4>{1, 2, 3, 4});
}

TEST_CASE("records: copy_run_state copies every field but the history rows") {
  Filler filler;
  RunState from;
  filler.fill(from);
  RunState to;
  to.history.resize(1);
  lpm::app::copy_run_state(from, to, /*arrays=*/true);
  // Only the history differs.
  CHECK(differences(to, from) == "history");
  CHECK(to.history.size() == 1);
  lpm::app::copy_run_state(from, to, /*arrays=*/false);
  CHECK(differences(to, from) == "displacement, displacement_before, history, preconditioner");
  CHECK(to.preconditioner.kind == lpm::solver::PreconditionerBasis::none);
  CHECK(to.preconditioner.displacement.empty());
  CHECK(to.displacement.empty());
  CHECK(to.displacement_before.empty());
}
