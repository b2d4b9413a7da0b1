#include "lpm/output/checkpoint.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "lpm/core/error.hpp"
#include "lpm/output/h5_archive.hpp"

namespace lpm::output {

namespace {

constexpr const char* kKind = "lpm-dr run checkpoint";

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

std::string join(const std::vector<std::string>& parts) {
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? "\n" : "") + parts[i];
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> parts;
  if (s.empty()) return parts;
  std::size_t begin = 0;
  for (;;) {
    const auto end = s.find('\n', begin);
    parts.push_back(s.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return parts;
}

/// Incremental XXH64 over several arrays: hash each array, then hash the list of hashes.
class Fingerprint {
 public:
  template <class T>
  void add(const std::vector<T>& v) {
    hashes_.push_back(v.size());
    hashes_.push_back(xxh64(v.data(), v.size() * sizeof(T)));
  }
  void add_bytes(const void* data, std::size_t size) {
    hashes_.push_back(size);
    hashes_.push_back(xxh64(data, size));
  }
  std::uint64_t value() const {
    return xxh64(hashes_.data(), hashes_.size() * sizeof(std::uint64_t));
  }

 private:
  std::vector<std::uint64_t> hashes_;
};

std::uint64_t get_u64_scalar(const H5Reader& in, const std::string& name) {
  return in.get_u64(name, 1)[0];
}

// The archive type of a field's values (output/record.hpp lists the fields): float64 for floating
// point, int64 for integers and flags.
template <class T>
using Stored = std::conditional_t<std::is_floating_point_v<T>, double, std::int64_t>;

template <class T>
using FieldType = typename std::decay_t<T>::value_type;

// The element type of a field: itself for a scalar, the element of an array or vector.
template <class T>
struct Element {
  using type = T;
};
template <class E, class A>
struct Element<std::vector<E, A>> {
  using type = E;
};
template <class E, std::size_t N>
struct Element<std::array<E, N>> {
  using type = E;
};

// A member that holds rows of another record (RunState::history).
template <class T>
inline constexpr bool kIsRows = false;
template <class Row>
inline constexpr bool kIsRows<std::vector<Row>> = std::is_class_v<Row>;

template <class S>
std::vector<S> get_stored(const H5Reader& in, const std::string& name, std::size_t count) {
  if constexpr (std::is_same_v<S, double>)
    return in.get_f64(name, count);
  else
    return in.get_i64(name, count);
}

// A stored value into the field's type; InputError (`where`: the file) if it does not fit.
template <class T, class S>
T from_stored(S value, const std::string& name, const std::string& where) {
  if constexpr (std::is_same_v<T, S>) {
    return value;
  } else if constexpr (std::is_same_v<T, bool>) {
    return value != 0;
  } else {
    static_assert(std::is_integral_v<T> && std::is_same_v<S, std::int64_t>);
    if (value < std::numeric_limits<T>::min() || value > std::numeric_limits<T>::max())
      throw InputError(where + ": " + name + " " + std::to_string(value) + " is out of range");
    return static_cast<T>(value);
  }
}

// Rows of a record (Row::for_each_field), one dataset per field: <group>rows, then
// <group><field> with rows × (values per row) entries, row after row.
template <class Row>
void put_rows(H5Writer& out, const std::string& group, const std::vector<Row>& rows) {
  out.put_scalar(group + "rows", static_cast<std::int64_t>(rows.size()));
  Row::for_each_field([&](const auto& field) {
    using T = FieldType<decltype(field)>;
    const std::string name = group + std::string(field.name);
    if constexpr (std::is_arithmetic_v<T>) {
      std::vector<Stored<T>> column(rows.size());
      for (std::size_t r = 0; r < rows.size(); ++r)
        column[r] = static_cast<Stored<T>>(rows[r].*field.member);
      out.put(name, std::span<const Stored<T>>(column));
    } else if constexpr (std::is_same_v<T, std::vector<double>> || kIsStdArray<T>) {
      using S = Stored<typename T::value_type>;
      std::vector<S> column;
      for (const auto& row : rows)
        for (const auto v : row.*field.member) column.push_back(static_cast<S>(v));
      out.put(name, std::span<const S>(column));
    } else {
      static_assert(kUnhandledFieldType<T>, "checkpoint: no dataset for this field type");
    }
  });
}

// The inverse of put_rows for `rows` rows; a std::vector<double> field holds columns.size()
// values per boundary group (`groups` of them). InputError for a dataset of another length.
template <class Row>
std::vector<Row> get_rows(const H5Reader& in, const std::string& group, std::size_t rows,
                          std::size_t groups, const std::string& where) {
  std::vector<Row> out;
  Row::for_each_field([&](const auto& field) {
    using T = FieldType<decltype(field)>;
    const std::string name = group + std::string(field.name);
    std::size_t width = 1;
    if constexpr (std::is_same_v<T, std::vector<double>>) width = field.columns.size() * groups;
    if constexpr (kIsStdArray<T>) width = std::tuple_size_v<T>;
    using S = Stored<typename Element<T>::type>;
    const auto column = get_stored<S>(in, name, rows * width);
    out.resize(
        rows);  // after the first dataset of the right length: no allocation from a bad count
    for (std::size_t r = 0; r < rows; ++r) {
      auto& value = out[r].*field.member;
      const auto first = column.begin() + static_cast<std::ptrdiff_t>(r * width);
      if constexpr (std::is_arithmetic_v<T>) {
        value = from_stored<T>(*first, name, where);
      } else if constexpr (std::is_same_v<T, std::vector<double>>) {
        value.assign(first, first + static_cast<std::ptrdiff_t>(width));
      } else if constexpr (kIsStdArray<T>) {
        for (std::size_t k = 0; k < width; ++k)
          value[k] = from_stored<typename T::value_type>(first[k], name, where);
      } else {
        static_assert(kUnhandledFieldType<T>, "checkpoint: no dataset for this field type");
      }
    }
  });
  return out;
}

// The preconditioner basis (solver/preconditioner_basis.hpp) under `group`: its kind, then arrays
// of the lengths that kind has (InputError naming the dataset otherwise), with 0/1 flags and
// intact/broken bond states.
solver::PreconditionerBasis read_basis(const H5Reader& in, const std::string& group,
                                       std::size_t dofs, std::size_t bond_ends,
                                       const std::string& where) {
  using Basis = solver::PreconditionerBasis;
  solver::PreconditionerBasis basis;
  const auto kind = in.scalar_i64(group + "kind");
  if (kind < Basis::none || kind > Basis::damaged)
    throw InputError(where + ": " + group + "kind " + std::to_string(kind) +
                     " is not a preconditioner basis (0 none, 1 intact, 2 damaged)");
  basis.kind = static_cast<Basis::Kind>(kind);
  basis.first_cg = in.scalar_i64(group + "first_cg");
  basis.excess_cg = in.scalar_i64(group + "excess_cg");
  if (basis.first_cg < -1 || basis.excess_cg < 0)
    throw InputError(where + ": " + group + "first_cg or excess_cg is out of range");
  const bool built = basis.kind != Basis::none, damaged = basis.kind == Basis::damaged;
  basis.constrained = in.get_u8(group + "constrained", built ? dofs : 0);
  basis.displacement = in.get_f64(group + "displacement", damaged ? dofs : 0);
  basis.bond_state = in.get_u8(group + "bond_state", damaged ? bond_ends : 0);
  auto check = [&](const std::vector<std::uint8_t>& values, const char* name) {
    for (std::size_t k = 0; k < values.size(); ++k)
      if (values[k] > 1)
        throw InputError(where + ": " + group + name + " holds the invalid value " +
                         std::to_string(values[k]) + " at " + std::to_string(k));
  };
  check(basis.constrained, "constrained");
  check(basis.bond_state, "bond_state");  // bonds::kIntact = 0, kBroken = 1
  return basis;
}

}  // namespace

std::string model_defining_json(const std::string& config_text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(config_text, nullptr, /*allow_exceptions=*/true,
                              /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file + ": malformed JSON: " + e.what());
  }
  if (j.is_object()) {
    j.erase("title");
    j.erase("output");
    if (auto s = j.find("solver"); s != j.end() && s->is_object()) {
      s->erase("max_iterations");
      if (s->empty()) j.erase(s);
    }
  }
  return j.dump();  // nlohmann::json keeps object keys sorted; numbers round-trip
}

std::uint64_t model_fingerprint(const ModelParts& m) {
  Fingerprint f;
  const int grid[3] = {m.grid.nx, m.grid.ny, m.grid.nz};
  f.add_bytes(grid, sizeof grid);
  f.add_bytes(&m.grid.radius, sizeof m.grid.radius);
  f.add(m.particles.site);
  f.add(m.particles.position);
  f.add(m.particles.ply);
  f.add(m.bonds.row_begin);
  f.add(m.bonds.neighbour);
  f.add(m.bonds.direction);
  if (!m.bonds.weight.empty()) f.add(m.bonds.weight);  // surface correction (absent = none)
  if (!m.bonds.ghosts.empty()) {                       // mirror rule
    f.add(m.bonds.ghosts.slot);
    f.add(m.bonds.ghosts.local_weight);
    f.add(m.bonds.ghosts.sum_weight);
    f.add(m.bonds.ghosts.cross_end);
    f.add(m.bonds.ghosts.cross_weight);
  }
  f.add(m.constants.k);
  f.add(m.constants.T);
  f.add_bytes(m.constants.rest_length, sizeof m.constants.rest_length);
  f.add(m.boundary.dof_kind);
  f.add(m.boundary.prescribed_displacement);
  f.add(m.boundary.applied_force);
  for (const auto& g : m.boundary.groups) {
    f.add_bytes(g.name.data(), g.name.size());
    f.add(g.members);
    f.add_bytes(g.prescription.data(), sizeof g.prescription);
    f.add_bytes(g.value.data(), sizeof g.value);
  }
  return f.value();
}

std::uint64_t critical_hash(const std::vector<double>& critical) {
  if (critical.empty()) return 0;
  return xxh64(critical.data(), critical.size() * sizeof(double));
}

namespace {
// What a serial and a distributed identity share: the version, the scene and its hash, the
// increments and the group names.
ModelIdentity scene_identity(const config::Scene& scene, const ModelParts& model,
                             const std::string& config_text) {
  ModelIdentity id;
  id.version = LPM_VERSION;
  id.title = scene.title;
  id.config = scene.source.string();
  id.scene_json = model_defining_json(config_text, id.config);
  id.scene_hash = xxh64(id.scene_json.data(), id.scene_json.size());
  id.increments = scene.increments;
  for (const auto& g : model.boundary.groups) id.groups.push_back(g.name);
  return id;
}
}  // namespace

ModelIdentity identify(const config::Scene& scene, const ModelParts& model,
                       const std::string& config_text, const std::vector<double>& critical) {
  ModelIdentity id = scene_identity(scene, model, config_text);
  id.model_fingerprint = model_fingerprint(model);
  id.critical_hash = critical_hash(critical);
  id.particles = static_cast<std::int64_t>(model.particles.size());
  id.bond_ends = static_cast<std::int64_t>(model.bonds.num_bond_ends());
  return id;
}

LatticePart lattice_part(const ModelParts& model, const core::Collective& collective,
                         const std::int64_t* global_index) {
  LatticePart part;
  part.collective = &collective;
  part.global_index = global_index;
  part.num_owned = model.particles.num_owned;
  part.owned_bond_ends = model.bonds.row_begin[part.num_owned];
  // Counts per process in rank order (= global order); exact as doubles below 2^53.
  const auto counts =
      collective.gather_in_order({static_cast<double>(part.num_owned),
                                  static_cast<double>(model.bonds.row_begin[part.num_owned])});
  for (int r = 0; r < collective.size(); ++r) {
    const auto particles = static_cast<std::uint64_t>(counts[2 * static_cast<std::size_t>(r)]);
    const auto ends = static_cast<std::uint64_t>(counts[2 * static_cast<std::size_t>(r) + 1]);
    if (r < collective.rank()) {
      part.first_particle += particles;
      part.first_bond_end += ends;
    }
    part.total_particles += particles;
    part.total_bond_ends += ends;
  }
  return part;
}

namespace {

template <class T>
void append(std::vector<std::uint8_t>& out, const T& value) {
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(&value);
  out.insert(out.end(), bytes, bytes + sizeof(T));
}

template <class T>
std::span<const std::uint8_t> bytes_of(std::span<const T> values) {
  return {reinterpret_cast<const std::uint8_t*>(values.data()), values.size_bytes()};
}

}  // namespace

std::uint64_t partitioned_model_fingerprint(const ModelParts& m, const LatticePart& part) {
  const std::size_t owned = part.distributed() ? part.num_owned : m.particles.size();
  auto global = [&](std::size_t i) {
    return part.global_index ? part.global_index[i] : static_cast<std::int64_t>(i);
  };
  // The owned rows, particle by particle, as records that name no local index, generated a few
  // thousand particles at a time (the hash does not depend on the cut).
  const auto& b = m.bonds;
  const auto& g = b.ghosts;
  const SliceProducer rows = [&](const auto& feed) {
    constexpr std::size_t kChunk = 4096;
    std::vector<std::uint8_t> record;
    for (std::size_t first = 0; first < owned; first += kChunk) {
      record.clear();
      for (std::size_t i = first; i < std::min(owned, first + kChunk); ++i) {
        for (int a = 0; a < 3; ++a) append(record, m.particles.site[3 * i + a]);
        for (int a = 0; a < 3; ++a) append(record, m.particles.position[3 * i + a]);
        append(record, m.particles.ply[i]);
        for (int a = 0; a < 3; ++a) {
          append(record, m.boundary.dof_kind[3 * i + a]);
          append(record, m.boundary.prescribed_displacement[3 * i + a]);
          append(record, m.boundary.applied_force[3 * i + a]);
        }
        append(record, b.row_begin[i + 1] - b.row_begin[i]);
        for (std::uint32_t e = b.row_begin[i]; e < b.row_begin[i + 1]; ++e) {
          append(record, global(static_cast<std::size_t>(b.neighbour[e])));
          append(record, b.direction[e]);
          if (!b.weight.empty()) append(record, b.weight[e]);
          if (g.empty()) continue;
          // The mirror rule's slot of this end: its weights and couplings.
          const std::uint32_t slot = g.slot[e];
          append(record, slot != 0);
          if (slot == 0) continue;
          append(record, g.local_weight[slot]);
          append(record, g.sum_weight[slot]);
          for (std::uint32_t c = g.cross_begin[slot]; c < g.cross_begin[slot + 1]; ++c) {
            append(record, b.direction[g.cross_end[c]]);  // a bond end of the same particle
            append(record, g.cross_weight[c]);
          }
        }
      }
      feed(std::span<const std::uint8_t>(record));
    }
  };
  // The groups' members, by global index (a process's members are owned ones, in order).
  std::vector<std::vector<std::int64_t>> members;
  for (const auto& group : m.boundary.groups) {
    auto& list = members.emplace_back();
    for (const auto i : group.members) list.push_back(global(static_cast<std::size_t>(i)));
  }
  std::vector<SliceProducer> produce{rows};
  for (const auto& list : members)
    produce.emplace_back(
        [&list](const auto& feed) { feed(bytes_of(std::span<const std::int64_t>(list))); });
  const auto digests = xxh64_in_rank_order(part.collective, produce);
  // What every process holds alike.
  Fingerprint f;
  const int grid[3] = {m.grid.nx, m.grid.ny, m.grid.nz};
  f.add_bytes(grid, sizeof grid);
  f.add_bytes(&m.grid.radius, sizeof m.grid.radius);
  const std::uint64_t total = part.distributed() ? part.total_particles : m.particles.size();
  f.add_bytes(&total, sizeof total);
  f.add(m.constants.k);
  f.add(m.constants.T);
  f.add_bytes(m.constants.rest_length, sizeof m.constants.rest_length);
  for (const auto& group : m.boundary.groups) {
    f.add_bytes(group.name.data(), group.name.size());
    f.add_bytes(group.prescription.data(), sizeof group.prescription);
    f.add_bytes(group.value.data(), sizeof group.value);
  }
  f.add(digests);
  return f.value();
}

ModelIdentity identify(const config::Scene& scene, const ModelParts& model,
                       const std::string& config_text, const std::vector<double>& critical,
                       const LatticePart& part) {
  ModelIdentity id = scene_identity(scene, model, config_text);
  id.model_fingerprint = partitioned_model_fingerprint(model, part);
  id.fingerprint_kind = kRowsFingerprint;
  // The owned rows' critical stretches are the whole lattice's in bond-end order: hashed along
  // the processes, the single-process critical_hash.
  const std::size_t owned_ends =
      critical.empty()
          ? 0
          : model.bonds.row_begin[part.distributed() ? part.num_owned : model.particles.size()];
  const auto digest = xxh64_in_rank_order(
      part.collective, {bytes_of(std::span<const double>(critical.data(), owned_ends))});
  id.critical_hash = critical.empty() ? 0 : digest[0];
  id.particles =
      static_cast<std::int64_t>(part.distributed() ? part.total_particles : model.particles.size());
  id.bond_ends = static_cast<std::int64_t>(part.distributed() ? part.total_bond_ends
                                                              : model.bonds.num_bond_ends());
  return id;
}

CheckpointStats write_checkpoint(const std::filesystem::path& path, const ModelIdentity& id,
                                 const RunState& s, double wall_seconds,
                                 std::span<const std::uint8_t> bond_state,
                                 const std::vector<VtkSeries::Entry>& vtk_entries) {
  return write_checkpoint(path, id, s, wall_seconds, bond_state, vtk_entries, LatticePart{});
}

CheckpointStats write_checkpoint(const std::filesystem::path& path, const ModelIdentity& id,
                                 const RunState& s, double wall_seconds,
                                 std::span<const std::uint8_t> bond_state,
                                 const std::vector<VtkSeries::Entry>& vtk_entries,
                                 const LatticePart& part) {
  const auto start = std::chrono::steady_clock::now();
#if defined(LPM_PARALLEL_HDF5)
  H5Writer out = part.distributed() ? H5Writer(path, part.comm) : H5Writer(path);
#else
  if (part.distributed())
    throw std::logic_error("a distributed checkpoint needs the MPI build (parallel HDF5)");
  H5Writer out(path);
#endif
  // An array split over the processes: each writes its owned slice (`per_owned` values per owned
  // particle, or the owned rows' bond ends), checksummed as the whole payload.
  auto put_split = [&](const std::string& name, auto values, std::size_t owned_count,
                       std::uint64_t offset, std::uint64_t total) {
    if (!part.distributed()) {
      out.put(name, values);
      return;
    }
#if defined(LPM_PARALLEL_HDF5)
    const auto slice = values.first(owned_count);
    const auto checksum = xxh64_in_rank_order(part.collective, {bytes_of(slice)})[0];
    out.put_part(name, slice, offset, total, checksum);
#else
    (void)owned_count, (void)offset, (void)total;
#endif
  };
  out.put_string("kind", kKind);
  out.put_scalar("layout_version", kCheckpointLayoutVersion);

  out.put_string("identity/version", id.version);
  out.put_string("identity/title", id.title);
  out.put_string("identity/config", id.config);
  out.put_string("identity/scene_json", id.scene_json);
  const std::uint64_t hashes[3] = {id.scene_hash, id.model_fingerprint, id.critical_hash};
  out.put("identity/scene_hash", std::span<const std::uint64_t>(hashes, 1));
  out.put("identity/model_fingerprint", std::span<const std::uint64_t>(hashes + 1, 1));
  out.put("identity/critical_hash", std::span<const std::uint64_t>(hashes + 2, 1));
  out.put_scalar("identity/particles", id.particles);
  out.put_scalar("identity/bond_ends", id.bond_ends);
  out.put_scalar("identity/increments", id.increments);
  out.put_string("identity/groups", join(id.groups));
  if (!id.fingerprint_kind.empty())
    out.put_string("identity/fingerprint_kind", id.fingerprint_kind);

  // The run state (RunState::for_each_field): scalars and per-DOF arrays, the bond states,
  // then the history rows.
  RunState::for_each_field([&](const auto& field) {
    using T = FieldType<decltype(field)>;
    const std::string name = "state/" + std::string(field.name);
    const auto& value = s.*field.member;
    if constexpr (std::is_floating_point_v<T>) {
      out.put_scalar(name, field.member == &RunState::wall_offset ? wall_seconds : value);
    } else if constexpr (std::is_arithmetic_v<T>) {
      out.put_scalar(name, static_cast<std::int64_t>(value));
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      put_split(name, std::span<const double>(value), 3 * part.num_owned, 3 * part.first_particle,
                3 * part.total_particles);
    } else if constexpr (std::is_same_v<T, solver::PreconditionerBasis>) {
      // Whole arrays, not slices: a distributed run stores no basis (app::Simulation refreshes
      // its preconditioner at every step start), so its arrays are empty, common to every process.
      if (part.distributed() && value.kind != solver::PreconditionerBasis::none)
        throw std::logic_error("a distributed checkpoint stores no preconditioner basis");
      const std::string group = std::string(field.name) + "/";
      out.put_scalar(group + "kind", static_cast<std::int64_t>(value.kind));
      out.put_scalar(group + "first_cg", value.first_cg);
      out.put_scalar(group + "excess_cg", value.excess_cg);
      out.put(group + "constrained", std::span<const std::uint8_t>(value.constrained));
      out.put(group + "displacement", std::span<const double>(value.displacement));
      out.put(group + "bond_state", std::span<const std::uint8_t>(value.bond_state));
    } else if constexpr (!kIsRows<T>) {
      static_assert(kUnhandledFieldType<T>, "checkpoint: no dataset for this field type");
    }
  });
  const std::size_t owned_ends = part.distributed() ? part.owned_bond_ends : 0;
  put_split("bonds/state", bond_state, owned_ends, part.first_bond_end, part.total_bond_ends);
  RunState::for_each_field([&](const auto& field) {
    if constexpr (kIsRows<FieldType<decltype(field)>>)
      put_rows(out, std::string(field.name) + "/", s.*field.member);
  });

  std::vector<double> times;
  std::vector<std::string> files;
  for (const auto& [t, f] : vtk_entries) {
    times.push_back(t);
    files.push_back(f);
  }
  out.put("vtk/times", std::span<const double>(times));
  out.put_string("vtk/files", join(files));
  out.commit();

  CheckpointStats stats;
  std::error_code ec;
  stats.bytes = std::filesystem::file_size(path, ec);
  if (ec) stats.bytes = 0;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  return read_checkpoint(path, LatticePart{});
}

void verify_slices(const Checkpoint& c, const LatticePart& part,
                   const std::filesystem::path& path) {
  if (!part.distributed()) return;
  std::vector<std::span<const std::uint8_t>> slices;
  for (const auto& [name, stored] : c.slice_checksums) {
    if (name == "bonds/state")
      slices.push_back(c.bond_state);
    else if (name == "state/displacement")
      slices.push_back(bytes_of(std::span<const double>(c.state.displacement)));
    else if (name == "state/displacement_before")
      slices.push_back(bytes_of(std::span<const double>(c.state.displacement_before)));
    else
      throw std::logic_error("verify_slices: no slice named " + name);
  }
  const auto digests = xxh64_in_rank_order(part.collective, slices);
  for (std::size_t k = 0; k < digests.size(); ++k)
    if (digests[k] != c.slice_checksums[k].second)
      throw InputError(quoted(path) + ": dataset '" + c.slice_checksums[k].first +
                       "' is corrupted (checksum mismatch)");
}

Checkpoint read_checkpoint(const std::filesystem::path& path, const LatticePart& part) {
  const H5Reader in(path);  // InputError: missing, not HDF5, truncated, damaged, no marker
  const std::string where = "checkpoint " + quoted(path);
  auto bad = [&](const std::string& what) { return InputError(where + ": " + what); };
  if (!in.has("kind") || in.get_string("kind") != kKind)
    throw bad("not an lpm-dr run checkpoint (an lpm-dr archive of another kind)");
  const auto layout = in.scalar_i64("layout_version");
  // Layout 1 had no preconditioner basis: a run resumed from it could not repeat the
  // uninterrupted run's arithmetic, so it is refused rather than resumed differently.
  if (layout != kCheckpointLayoutVersion)
    throw bad("checkpoint layout version " + std::to_string(layout) +
              " is not supported (this lpm-dr reads " + std::to_string(kCheckpointLayoutVersion) +
              (layout < kCheckpointLayoutVersion
                   ? "; it was written by an older lpm-dr, whose preconditioner basis it lacks"
                   : "") +
              ")");

  Checkpoint c;
  auto& id = c.identity;
  id.version = in.get_string("identity/version");
  id.title = in.get_string("identity/title");
  id.config = in.get_string("identity/config");
  id.scene_json = in.get_string("identity/scene_json");
  id.scene_hash = get_u64_scalar(in, "identity/scene_hash");
  id.model_fingerprint = get_u64_scalar(in, "identity/model_fingerprint");
  id.critical_hash = get_u64_scalar(in, "identity/critical_hash");
  id.particles = in.scalar_i64("identity/particles");
  id.bond_ends = in.scalar_i64("identity/bond_ends");
  id.increments = in.scalar_i64("identity/increments");
  id.groups = split(in.get_string("identity/groups"));
  if (in.has("identity/fingerprint_kind"))
    id.fingerprint_kind = in.get_string("identity/fingerprint_kind");
  if (xxh64(id.scene_json.data(), id.scene_json.size()) != id.scene_hash)
    throw bad("the stored scene does not match its hash (damaged or forged)");
  if (id.particles < 1 || id.bond_ends < 0 || id.increments < 1)
    throw bad("implausible particle/bond/increment counts");

  auto& s = c.state;
  const auto dofs = 3 * static_cast<std::size_t>(id.particles);
  // A part reads its slices of a checkpoint of the same lattice; one of another size is left
  // to check_compatible, which names what differs.
  const bool same_size = static_cast<std::uint64_t>(id.particles) == part.total_particles &&
                         static_cast<std::uint64_t>(id.bond_ends) == part.total_bond_ends;
  auto split_array = [&](const std::string& name) {
    if (!part.distributed()) return in.get_f64(name, dofs);
    if (!same_size) return std::vector<double>{};
    c.slice_checksums.emplace_back(name, in.stored_checksum(name));
    return in.get_f64_part(name, 3 * part.first_particle, 3 * part.num_owned, dofs);
  };
  RunState::for_each_field([&](const auto& field) {
    using T = FieldType<decltype(field)>;
    const std::string name = "state/" + std::string(field.name);
    auto& value = s.*field.member;
    if constexpr (std::is_floating_point_v<T>) {
      value = in.scalar_f64(name);
    } else if constexpr (std::is_arithmetic_v<T>) {
      value = from_stored<T>(in.scalar_i64(name), name, where);
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      value = split_array(name);
    } else if constexpr (std::is_same_v<T, solver::PreconditionerBasis>) {
      value = read_basis(in, std::string(field.name) + "/", dofs,
                         static_cast<std::size_t>(id.bond_ends), where);
    } else if constexpr (!kIsRows<T>) {
      static_assert(kUnhandledFieldType<T>, "checkpoint: no dataset for this field type");
    }
  });
  if (s.increment < 1 || s.increment > id.increments + 1)
    throw bad("state/increment " + std::to_string(s.increment) + " is outside 1.." +
              std::to_string(id.increments + 1));
  if (s.cut_level < 0 || s.cut_level > 62)
    throw bad("state/cut_level " + std::to_string(s.cut_level) + " is out of range");
  if (!(s.lambda >= 0 && s.lambda <= 1 && s.lambda_before >= 0 && s.lambda_before <= s.lambda))
    throw bad("the stored load factors are out of range");
  if (!part.distributed()) {
    c.bond_state = in.get_u8("bonds/state", static_cast<std::size_t>(id.bond_ends));
  } else if (same_size) {
    c.slice_checksums.emplace_back("bonds/state", in.stored_checksum("bonds/state"));
    c.bond_state = in.get_u8_part("bonds/state", part.first_bond_end, part.owned_bond_ends,
                                  static_cast<std::size_t>(id.bond_ends));
  }

  RunState::for_each_field([&](const auto& field) {
    using T = FieldType<decltype(field)>;
    if constexpr (kIsRows<T>) {
      const std::string group = std::string(field.name) + "/";
      const auto rows = in.scalar_i64(group + "rows");
      if (rows < 0) throw bad("negative " + std::string(field.name) + " row count");
      s.*field.member = get_rows<typename T::value_type>(in, group, static_cast<std::size_t>(rows),
                                                         id.groups.size(), where);
    }
  });
  for (std::size_t r = 0; r < s.history.size(); ++r)
    if (s.history[r].increment < 1 || s.history[r].increment > id.increments)
      throw bad("history row " + std::to_string(r + 1) + " has increment " +
                std::to_string(s.history[r].increment));

  const auto times = in.get_f64("vtk/times");
  const auto files = split(in.get_string("vtk/files"));
  if (files.size() != times.size()) throw bad("vtk/times and vtk/files differ in length");
  for (std::size_t k = 0; k < times.size(); ++k) c.vtk_entries.emplace_back(times[k], files[k]);
  return c;
}

namespace {
std::string describe_value(const nlohmann::json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

/// Human-readable list of what differs between two model-defining configs.
std::string scene_differences(const std::string& before_text, const std::string& after_text) {
  const auto before = nlohmann::json::parse(before_text, nullptr, false);
  const auto after = nlohmann::json::parse(after_text, nullptr, false);
  if (before.is_discarded() || after.is_discarded()) return "the model-defining config differs";
  const auto patch = nlohmann::json::diff(before, after);
  std::ostringstream out;
  std::size_t shown = 0;
  for (const auto& op : patch) {
    if (shown == 4) {
      out << "; and " << patch.size() - shown << " more";
      break;
    }
    const std::string pointer = op.value("path", "");
    std::string key = pointer.empty() ? "(root)" : pointer.substr(1);
    for (auto& ch : key)
      if (ch == '/') ch = '.';
    if (shown++) out << "; ";
    const std::string o = op.value("op", "");
    auto before_value = [&]() -> std::string {
      try {
        return describe_value(before.at(nlohmann::json::json_pointer(pointer)));
      } catch (const nlohmann::json::exception&) {
        return "?";
      }
    };
    const std::string after_value = op.contains("value") ? describe_value(op["value"]) : "?";
    const bool appended = key.size() >= 2 && key.compare(key.size() - 2, 2, ".-") == 0;
    if (appended) key.resize(key.size() - 2);
    if (appended && o == "add") {
      out << "an entry was added to " << key << " (" << after_value << ")";
    } else if (o == "replace") {
      out << key << " changed from " << before_value() << " to " << after_value;
    } else if (o == "add") {
      out << key << " was added (" << after_value << ")";
    } else if (o == "remove") {
      out << key << " was removed (was " << before_value() << ")";
    } else {
      out << key << " differs";
    }
  }
  return out.str();
}
}  // namespace

void check_compatible(const Checkpoint& c, const ModelIdentity& now,
                      const std::filesystem::path& path) {
  const auto& was = c.identity;
  const std::string where = "checkpoint " + quoted(path);
  if (was.version != now.version)
    throw InputError(where + " was written by lpm-dr " + was.version + "; this is lpm-dr " +
                     now.version +
                     ": a resumed run is only bitwise identical with the same program version");
  if (was.scene_hash != now.scene_hash) {
    const auto stem = [](const std::string& p) {
      return std::filesystem::path(p).filename().string();
    };
    const std::string differences = scene_differences(was.scene_json, now.scene_json);
    if (was.title != now.title || stem(was.config) != stem(now.config)) {
      throw InputError(where + " belongs to a different scene: it was written for '" + was.title +
                       "' (" + was.config + ", " + std::to_string(was.particles) + " particles, " +
                       std::to_string(was.bond_ends / 2) + " bonds), not for '" + now.title +
                       "' (" + now.config + ", " + std::to_string(now.particles) + " particles, " +
                       std::to_string(now.bond_ends / 2) + " bonds); differences: " + differences);
    }
    throw InputError(
        where +
        " does not match the config: the model was edited since the checkpoint was written (" +
        differences + "); only title, output.* and solver.max_iterations may change on a restart");
  }
  if (was.particles != now.particles || was.bond_ends != now.bond_ends ||
      was.groups != now.groups || was.increments != now.increments)
    throw InputError(where + ": the model built from the config has " +
                     std::to_string(now.particles) + " particles and " +
                     std::to_string(now.bond_ends / 2) + " bonds, the checkpoint's had " +
                     std::to_string(was.particles) + " and " + std::to_string(was.bond_ends / 2) +
                     " (same config, but this program builds the model differently)");
  if (was.fingerprint_kind != now.fingerprint_kind)
    throw InputError(
        where + ": its model fingerprint is of another kind ('" +
        (was.fingerprint_kind.empty() ? std::string("whole arrays") : was.fingerprint_kind) +
        "') than the one checked here; a checkpoint of the single-process build restarts in the "
        "single-process lpm-dr only (docs/distributed.md, \"Checkpoints\")");
  if (was.model_fingerprint != now.model_fingerprint)
    throw InputError(
        where +
        ": the model built from the same config differs from the checkpoint's (lattice, bonds, "
        "constants or boundary; this program builds the model differently)");
  if (was.critical_hash != now.critical_hash)
    throw InputError(where +
                     ": the critical bond stretches computed from the same config differ from the "
                     "checkpoint's (this program derives them differently)");
}

void check_bond_states(const ModelParts& model, std::span<const std::uint8_t> state,
                       const std::filesystem::path& path) {
  const auto& bonds = model.bonds;
  if (state.size() != bonds.num_bond_ends())
    throw InputError("checkpoint " + quoted(path) + ": " + std::to_string(state.size()) +
                     " bond states, the model has " + std::to_string(bonds.num_bond_ends()) +
                     " bond ends");
  for (std::size_t b = 0; b < state.size(); ++b) {
    if (state[b] != bonds::kIntact && state[b] != bonds::kBroken)
      throw InputError("checkpoint " + quoted(path) + ": bond end " + std::to_string(b) +
                       " has the invalid state " + std::to_string(state[b]));
  }
  for (std::size_t i = 0; i < model.particles.size(); ++i)
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
      if (static_cast<std::size_t>(bonds.neighbour[b]) > i && state[b] != state[bonds.mate(b)])
        throw InputError("checkpoint " + quoted(path) + ": the two ends of a bond of particle " +
                         std::to_string(i) + " disagree on whether it is broken");
}

}  // namespace lpm::output
