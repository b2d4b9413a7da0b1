// Checkpoints (output/checkpoint): every RunState field survives a round trip exactly, the model
// identity refuses foreign and edited scenes and accepts output-only edits, and — in process —
// a run stopped after an increment and resumed from its checkpoint ends bitwise identical to an
// uninterrupted one (RunState + bond states are all a resumed run needs).
#include "lpm/output/checkpoint.hpp"

#include <doctest/doctest.h>
#include <hdf5.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>
#include <functional>
#include <limits>

#include "../support/scenes.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/output/atomic_file.hpp"
#include "lpm/output/h5_archive.hpp"

namespace fs = std::filesystem;
using lpm::app::RunState;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    static int counter = 0;
    path = fs::temp_directory_path() /
           ("lpm_test_checkpoint_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

// A notched [0/90] coupon (640 particles) whose bonds start to break in increment 4 of 5.
std::string notched_coupon(const std::string& e2 = "9080", const std::string& extra_output = "") {
  return lpm::test::notched_cross_ply("0.012", 5,
                                      R"(  "failure": {"enabled": true},
  "output": {"vtk_every": 0, "checkpoint_every": 0)" +
                                          extra_output + "}",
                                      e2);
}

// Another scene: a plain elastic coupon.
std::string foreign_scene() {
  return R"({"title": "small cross-ply coupon", "units": "mm-N-MPa", "lattice": {"radius": 0.125},
    "materials": {"IM7": {"E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
                          "nu12": 0.32, "nu13": 0.32, "nu23": 0.30}},
    "laminate": {"plies": [{"material": "IM7", "angle": 0, "thickness": 0.5}]},
    "specimen": {"length": 2, "width": 1},
    "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
                 {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.002}}]})";
}

lpm::app::Model build(const std::string& text, const std::string& name = "coupon.json") {
  return lpm::app::build_model(lpm::config::parse_scene(text, name));
}

lpm::output::ModelIdentity identity_of(const lpm::app::Model& m, const std::string& text) {
  std::vector<double> critical;
  if (m.scene.failure.enabled) critical = lpm::app::critical_stretches(m);
  return lpm::output::identify(m.scene, lpm::app::model_parts(m), text, critical);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const lpm::InputError& e) {
    return e.what();
  }
  return "";
}

bool same_row(const lpm::output::HistoryRow& a, const lpm::output::HistoryRow& b, bool with_wall) {
  return a.increment == b.increment && a.load_factor == b.load_factor &&
         a.group_values == b.group_values && a.strain_energy == b.strain_energy &&
         a.broken_bonds == b.broken_bonds && a.bonds_broken_in_row == b.bonds_broken_in_row &&
         a.iterations == b.iterations && a.residual == b.residual &&
         a.external_work == b.external_work && a.released_energy == b.released_energy &&
         a.relaxation_loss == b.relaxation_loss && a.broken_by_group == b.broken_by_group &&
         (!with_wall || a.wall_seconds == b.wall_seconds);
}

}  // namespace

TEST_CASE(
    "checkpoint: every RunState field, the bond states and the VTK entries round-trip exactly") {
  TempDir dir;
  const auto text = notched_coupon();
  const auto model = build(text);
  const auto id = identity_of(model, text);
  RunState s;
  s.increment = 4;
  s.lambda = 0.7000000000000001;
  s.lambda_before = 0.6;
  s.cut_level = 3;
  s.external_work = 1.0 / 3.0;
  s.released_energy = std::numeric_limits<double>::denorm_min();
  s.total_iterations = (std::int64_t{1} << 40) + 17;
  s.finished = true;
  const std::size_t dofs = 3 * model.particles.size();
  for (std::size_t k = 0; k < dofs; ++k) {
    s.displacement.push_back(1e-3 * std::sin(static_cast<double>(k)));
    s.displacement_before.push_back(-1e-17 * static_cast<double>(k));
  }
  for (int r = 0; r < 5; ++r) {
    lpm::output::HistoryRow h;
    h.increment = 1 + r / 2;
    h.load_factor = 0.1 * r;
    for (int g = 0; g < 12; ++g) h.group_values.push_back(r * 100.0 + g + 0.125);
    h.strain_energy = 3.5 * r;
    h.broken_bonds = 7 * r;
    h.bonds_broken_in_row = r;
    h.iterations = 1000 + r;
    h.residual = 1e-7 / (r + 1);
    h.external_work = -0.0;
    h.released_energy = 2.0 * r;
    h.relaxation_loss = -1e-300;
    h.broken_by_group = {r, 2 * r, 3 * r, 4 * r};
    h.wall_seconds = 0.001 * r;
    s.history.push_back(h);
  }
  std::vector<std::uint8_t> bonds(model.bonds.num_bond_ends(), 0);
  for (std::size_t b = 0; b < bonds.size(); b += 5) bonds[b] = 1;
  const std::vector<lpm::output::VtkSeries::Entry> vtk{{1, "snapshot_000001.vtu"},
                                                       {3, "snapshot_000003.vtu"}};
  const auto path = dir.path / "checkpoint.h5";
  const auto stats = lpm::output::write_checkpoint(path, id, s, 12.25, bonds, vtk);
  CHECK(stats.bytes == fs::file_size(path));
  CHECK_FALSE(fs::exists(lpm::output::temporary_path_for(path)));

  const auto c = lpm::output::read_checkpoint(path);
  CHECK(c.identity.version == LPM_VERSION);
  CHECK(c.identity.scene_json == id.scene_json);
  CHECK(c.identity.scene_hash == id.scene_hash);
  CHECK(c.identity.model_fingerprint == id.model_fingerprint);
  CHECK(c.identity.critical_hash == id.critical_hash);
  CHECK(c.identity.critical_hash != 0);
  CHECK(c.identity.particles == static_cast<std::int64_t>(model.particles.size()));
  CHECK(c.identity.groups == std::vector<std::string>{"left", "right"});
  CHECK(c.state.increment == s.increment);
  CHECK(c.state.lambda == s.lambda);
  CHECK(c.state.lambda_before == s.lambda_before);
  CHECK(c.state.cut_level == s.cut_level);
  CHECK(c.state.external_work == s.external_work);
  CHECK(c.state.released_energy == s.released_energy);
  CHECK(c.state.total_iterations == s.total_iterations);
  CHECK(c.state.wall_offset == 12.25);
  CHECK(c.state.finished == s.finished);
  CHECK(c.state.displacement == s.displacement);
  CHECK(c.state.displacement_before == s.displacement_before);
  REQUIRE(c.state.history.size() == s.history.size());
  for (std::size_t r = 0; r < s.history.size(); ++r)
    CHECK(same_row(c.state.history[r], s.history[r], true));
  CHECK(std::signbit(c.state.history[0].external_work));
  CHECK(c.bond_state == bonds);
  CHECK(c.vtk_entries == vtk);
  CHECK_NOTHROW(lpm::output::check_compatible(c, id, path));
}

TEST_CASE(
    "checkpoint: the model identity ignores title, output.* and solver.max_iterations, nothing "
    "else") {
  const auto base = lpm::output::model_defining_json(notched_coupon(), "a.json");
  // Comments, key order, number spelling and the ignored keys do not matter.
  const std::string same = R"({ // a comment
    "output": {"directory": "elsewhere", "vtk_every": 3}, "title": "renamed",
    "solver": {"max_iterations": 5},
    "units": "mm-N-MPa", "lattice": {"radius": 1e-1},)" +
                           notched_coupon().substr(notched_coupon().find("\"materials\""));
  CHECK(lpm::output::model_defining_json(same, "b.json") == base);
  CHECK(lpm::output::model_defining_json(notched_coupon("9081"), "a.json") != base);
  CHECK(base.find("output") == std::string::npos);
  CHECK(base.find("title") == std::string::npos);
  CHECK_THROWS_AS(lpm::output::model_defining_json("{ nope", "c.json"), lpm::InputError);
}

namespace {
// The state of a model before its first step: zero displacements, no history.
RunState unloaded_state(const lpm::app::Model& model) {
  RunState s;
  s.displacement.assign(3 * model.particles.size(), 0.0);
  s.displacement_before = s.displacement;
  return s;
}
}  // namespace

TEST_CASE(
    "checkpoint: a foreign scene, an edited model or another version is refused with a message "
    "saying which") {
  TempDir dir;
  const auto text = notched_coupon();
  const auto model = build(text);
  const auto id = identity_of(model, text);
  RunState s = unloaded_state(model);
  const auto path = dir.path / "checkpoint.h5";
  lpm::output::write_checkpoint(path, id, s, 0, model.bonds.state, {});
  const auto c = lpm::output::read_checkpoint(path);

  // Output-only edits and the iteration limit are fine.
  const auto relaxed = notched_coupon("9080", R"(, "directory": "other")");
  CHECK_NOTHROW(lpm::output::check_compatible(c, identity_of(build(relaxed), relaxed), path));

  const auto edited = notched_coupon("9000");
  auto msg =
      error_of([&] { lpm::output::check_compatible(c, identity_of(build(edited), edited), path); });
  CHECK(msg.find("model was edited") != std::string::npos);
  CHECK(msg.find("materials.IM7.E2 changed from 9080 to 9000") != std::string::npos);

  const auto foreign = foreign_scene();
  msg = error_of([&] {
    lpm::output::check_compatible(c, identity_of(build(foreign, "other.json"), foreign), path);
  });
  CHECK(msg.find("different scene") != std::string::npos);
  CHECK(msg.find("'notched cross-ply coupon'") != std::string::npos);

  auto other_version = id;
  other_version.version = "0.0.0-other";
  msg = error_of([&] { lpm::output::check_compatible(c, other_version, path); });
  CHECK(msg.find("lpm-dr 0.0.0-other") != std::string::npos);

  auto rebuilt = id;
  rebuilt.model_fingerprint ^= 1;
  msg = error_of([&] { lpm::output::check_compatible(c, rebuilt, path); });
  CHECK(msg.find("builds the model differently") != std::string::npos);
  rebuilt = id;
  rebuilt.critical_hash ^= 1;
  msg = error_of([&] { lpm::output::check_compatible(c, rebuilt, path); });
  CHECK(msg.find("critical bond stretches") != std::string::npos);
}

TEST_CASE("checkpoint: inconsistent bond states and damaged files are refused") {
  TempDir dir;
  const auto text = notched_coupon();
  const auto model = build(text);
  std::vector<std::uint8_t> bonds(model.bonds.num_bond_ends(), 0);
  bonds[0] = 1;  // one end broken, its mate intact
  auto msg = error_of(
      [&] { lpm::output::check_bond_states(lpm::app::model_parts(model), bonds, "x.h5"); });
  CHECK(msg.find("disagree") != std::string::npos);
  bonds[0] = 7;
  msg = error_of(
      [&] { lpm::output::check_bond_states(lpm::app::model_parts(model), bonds, "x.h5"); });
  CHECK(msg.find("invalid state") != std::string::npos);
  bonds.pop_back();
  msg = error_of(
      [&] { lpm::output::check_bond_states(lpm::app::model_parts(model), bonds, "x.h5"); });
  CHECK(msg.find("bond states") != std::string::npos);

  // Not a checkpoint: an lpm-dr archive of another kind.
  const auto other = dir.path / "other.h5";
  {
    lpm::output::H5Writer w(other);
    w.put_scalar("x", 1.0);
    w.commit();
  }
  msg = error_of([&] { (void)lpm::output::read_checkpoint(other); });
  CHECK(msg.find("not an lpm-dr run checkpoint") != std::string::npos);
  msg = error_of([&] { (void)lpm::output::read_checkpoint(dir.path / "missing.h5"); });
  CHECK(msg.find("does not exist") != std::string::npos);
}

TEST_CASE(
    "checkpoint: in process, a run stopped after increment 4 (bonds broken) and resumed ends "
    "bitwise identical") {
  TempDir dir;
  const auto text = notched_coupon();

  // Uninterrupted.
  auto ref_model = build(text);
  lpm::app::RunOptions ref_options;
  ref_options.output_directory = dir.path / "ref";
  ref_options.quiet = true;
  lpm::app::Simulation ref(ref_model, ref_options);
  ref.run();

  // Stopped (as by SIGTERM) once increment 4 is done; checkpointed.
  std::atomic<int> stop{0};
  auto a_model = build(text);
  lpm::app::RunOptions a_options = ref_options;
  a_options.output_directory = dir.path / "a";
  a_options.stop_signal = &stop;
  lpm::app::Simulation a(a_model, a_options);
  lpm::app::RunCallbacks callbacks;
  callbacks.on_increment = [&](const lpm::app::Simulation& s, bool) {
    if (s.state().increment - 1 == 4) stop = SIGTERM;
  };
  a.add_observer(callbacks);
  const auto a_summary = a.run();
  REQUIRE(a_summary.stopped_by_signal == SIGTERM);
  REQUIRE(a.state().increment == 5);
  const auto path = dir.path / "checkpoint.h5";
  lpm::output::write_checkpoint(path, identity_of(a_model, text), a.state(), a.elapsed(),
                                a_model.bonds.state, {});

  // Resumed in a fresh model and simulation.
  auto b_model = build(text);
  lpm::app::RunOptions b_options = ref_options;
  b_options.output_directory = dir.path / "b";
  lpm::app::Simulation b(b_model, b_options);
  auto c = lpm::output::read_checkpoint(path);
  lpm::output::check_compatible(c, identity_of(b_model, text), path);
  lpm::output::check_bond_states(lpm::app::model_parts(b_model), c.bond_state, path);
  std::copy(c.bond_state.begin(), c.bond_state.end(), b_model.bonds.state.begin());
  b.restore(std::move(c.state));
  b.run();

  const auto& r = ref.state();
  const auto& s = b.state();
  REQUIRE(r.history.size() == s.history.size());
  for (std::size_t k = 0; k < r.history.size(); ++k)
    CHECK(same_row(r.history[k], s.history[k], false));
  CHECK(r.displacement == s.displacement);
  CHECK(r.displacement_before == s.displacement_before);
  CHECK(ref_model.bonds.state == b_model.bonds.state);
  CHECK(r.lambda == s.lambda);
  CHECK(r.external_work == s.external_work);
  CHECK(r.released_energy == s.released_energy);
  CHECK(r.total_iterations == s.total_iterations);
  // Bonds broke before and after the restart point.
  const auto broken_at_restart = a.state().history.back().broken_bonds;
  CHECK(broken_at_restart > 0);
  CHECK(r.history.back().broken_bonds > broken_at_restart);
}

TEST_CASE(
    "checkpoint: a missing, tampered or inconsistent preconditioner basis is refused naming its "
    "dataset") {
  TempDir dir;
  const auto text = notched_coupon();
  const auto model = build(text);
  const auto id = identity_of(model, text);
  const std::size_t dofs = 3 * model.particles.size();
  RunState s = unloaded_state(model);
  // A damaged basis: every array in use.
  auto& basis = s.preconditioner;
  basis.kind = lpm::solver::PreconditionerBasis::damaged;
  basis.constrained.assign(dofs, 0);
  basis.constrained[0] = 1;
  basis.displacement.assign(dofs, 1e-3);
  basis.bond_state = model.bonds.state;
  basis.first_cg = 6;
  basis.excess_cg = 31;
  const auto path = dir.path / "checkpoint.h5";
  auto write = [&](const RunState& state) {
    lpm::output::write_checkpoint(path, id, state, 0, model.bonds.state, {});
  };
  write(s);
  CHECK(lpm::output::read_checkpoint(path).state.preconditioner == basis);

  // A dataset of the basis removed from the file.
  for (const char* name :
       {"preconditioner/kind", "preconditioner/constrained", "preconditioner/displacement",
        "preconditioner/bond_state", "preconditioner/excess_cg"}) {
    write(s);
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(file >= 0);
    REQUIRE(H5Ldelete(file, name, H5P_DEFAULT) >= 0);
    H5Fclose(file);
    const auto msg = error_of([&] { (void)lpm::output::read_checkpoint(path); });
    INFO(msg);
    CHECK(msg.find(std::string("dataset '") + name + "' is missing") != std::string::npos);
  }

  // A value of the basis changed behind the checksum's back.
  write(s);
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(file >= 0);
    const hid_t d = H5Dopen2(file, "preconditioner/displacement", H5P_DEFAULT);
    REQUIRE(d >= 0);
    std::vector<double> values(dofs, 2e-3);
    REQUIRE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0);
    H5Dclose(d);
    H5Fclose(file);
  }
  auto msg = error_of([&] { (void)lpm::output::read_checkpoint(path); });
  CHECK(msg.find("dataset 'preconditioner/displacement'") != std::string::npos);
  CHECK(msg.find("corrupted") != std::string::npos);

  // Consistent files of an inconsistent basis: arrays of other lengths than its kind has, flags
  // and states that are not 0/1, an unknown kind.
  auto bad = s;
  bad.preconditioner.bond_state.pop_back();
  write(bad);
  msg = error_of([&] { (void)lpm::output::read_checkpoint(path); });
  CHECK(msg.find("preconditioner/bond_state") != std::string::npos);
  bad = s;
  bad.preconditioner.kind = lpm::solver::PreconditionerBasis::intact;  // with a displacement
  write(bad);
  msg = error_of([&] { (void)lpm::output::read_checkpoint(path); });
  CHECK(msg.find("preconditioner/displacement") != std::string::npos);
  bad = s;
  bad.preconditioner.constrained[1] = 2;
  write(bad);
  msg = error_of([&] { (void)lpm::output::read_checkpoint(path); });
  CHECK(msg.find("preconditioner/constrained holds the invalid value 2") != std::string::npos);
  bad = s;
  bad.preconditioner.kind = static_cast<lpm::solver::PreconditionerBasis::Kind>(5);
  write(bad);
  msg = error_of([&] { (void)lpm::output::read_checkpoint(path); });
  CHECK(msg.find("preconditioner/kind 5") != std::string::npos);
}
