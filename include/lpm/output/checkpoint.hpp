#pragma once
// Run checkpoints (docs/cli.md: checkpoint.h5, --restart). A checkpoint holds everything a resumed
// run needs to repeat the arithmetic of an uninterrupted one — RunState (every field, all
// history rows) and the bond states — plus the identity of the model it belongs to, so a
// checkpoint of another scene or of an edited model is refused with a message saying which.
//
// What is NOT stored, because it is rebuilt from the config, deterministically:
//   * the model (lattice, bonds, constants, boundary) and the per-bond critical stretches: the
//     checkpoint keeps XXH64 fingerprints of both and a restart verifies that they match;
//   * the relaxation's fictitious masses (recomputed from the bond states by Simulation::restore)
//     and velocities (every relax() call starts from rest).
//
// Model identity: the config with the keys that do not define the model removed (title,
// output.*, solver.max_iterations), canonicalised (comments dropped, keys sorted, numbers in
// round-trip form) — stored as text, so a refusal can name the edited keys — and its XXH64.
//
// Archive layout (output::H5Writer, every dataset checksummed; checkpoint layout version 2):
//   kind = "lpm-dr run checkpoint", layout_version
//   identity/  version, title, config, scene_json, scene_hash, model_fingerprint,
//              critical_hash, particles, bond_ends, increments, groups ('\n'-joined names)
//   state/     one dataset per scalar or per-DOF field of RunState::for_each_field, in its
//              order (increment, lambda, lambda_before, cut_level, external_work,
//              released_energy, total_iterations, wall_seconds, finished, displacement,
//              displacement_before): integers and flags int64 scalars, doubles float64 scalars,
//              arrays float64 of 3·particles
//   bonds/state
//   history/   rows, then one array per output::HistoryRow::for_each_field entry (int64 or float64,
//              rows × values per row: group_values 6·groups, broken_by_group 4)
//   preconditioner/  kind (int64: 0 none, 1 intact, 2 damaged), first_cg, excess_cg (int64),
//              constrained (uint8, 3·particles unless none), displacement (float64, 3·particles
//              when damaged, else empty), bond_state (uint8, one per bond end when damaged):
//              the basis of the Newton methods' factor or AMG hierarchy
//              (solver/preconditioner_basis.hpp), which a restarted run rebuilds from. Layout 2
//              added it; a layout 1 file is refused (it cannot resume the same arithmetic).
//   vtk/       times, files: the .pvd entries written up to this state
// Adding a field to either record adds a dataset (tests/output/test_records.cpp pins layout 2):
// bump kCheckpointLayoutVersion with it, and refuse or convert the older layout in read_checkpoint.
//
// A distributed run (docs/distributed.md, "Checkpoints") writes the same layout into one file
// through parallel HDF5, every dataset keyed by global order: state/displacement and
// state/displacement_before hold 3 values per particle of the whole lattice, bonds/state one per
// bond end of the whole lattice in the single-process order (rows in global particle order, each
// sorted by direction), each process writing its owned particles' slice; their checksums are
// the XXH64 of the whole payload (output::xxh64_in_rank_order), so they do not depend on the
// number of processes. The rest is every process's common values, written by process 0; its
// preconditioner/ basis is always `none` (a distributed run refreshes its preconditioner at every
// step start instead). Its
// identity differs in one dataset: identity/model_fingerprint is partitioned_model_fingerprint
// (a single process cannot form the other one's global arrays without the whole lattice, nor a
// part the single-process one), named by identity/fingerprint_kind = "rows in global order";
// a single-process checkpoint has no fingerprint_kind. Any number of processes, and the
// single-process build, restart from it.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "lpm/config/scene.hpp"
#include "lpm/core/collective.hpp"
#include "lpm/output/model_parts.hpp"
#include "lpm/output/run_state.hpp"
#include "lpm/output/vtk.hpp"

#if defined(LPM_PARALLEL_HDF5)
#include <mpi.h>
#endif

namespace lpm::output {

inline constexpr std::int64_t kCheckpointLayoutVersion = 2;

/// Which model a checkpoint belongs to.
struct ModelIdentity {
  std::string version;     // program version (LPM_VERSION)
  std::string title;       // informative only
  std::string config;      // config path as given; informative only
  std::string scene_json;  // canonical model-defining config
  std::uint64_t scene_hash = 0;
  std::uint64_t model_fingerprint = 0;  // lattice, bonds, constants, boundary of the built model
  std::uint64_t critical_hash = 0;      // critical stretches (0 when failure is disabled)
  std::int64_t particles = 0, bond_ends = 0, increments = 0;
  std::vector<std::string> groups;
  std::string fingerprint_kind;  // "" (model_fingerprint) or kRowsFingerprint
};

/// identity/fingerprint_kind of a checkpoint whose model_fingerprint is
/// partitioned_model_fingerprint.
inline constexpr const char* kRowsFingerprint = "rows in global order";

/// Which part of the whole lattice a process's model is (a distributed run): its owned particles
/// (the first num_owned in its store) are the global ones [first_particle, first_particle +
/// num_owned), their rows' bond ends the global bond ends [first_bond_end, ...). `collective`
/// null: the model is the whole lattice (the other fields are then unused).
struct LatticePart {
  const core::Collective* collective = nullptr;
  const std::int64_t* global_index = nullptr;  // per stored particle
  std::size_t num_owned = 0;
  std::size_t owned_bond_ends = 0;  // the owned rows' bond ends, first in the store's table
  std::uint64_t first_particle = 0, total_particles = 0;
  std::uint64_t first_bond_end = 0, total_bond_ends = 0;
#if defined(LPM_PARALLEL_HDF5)
  MPI_Comm comm = MPI_COMM_NULL;  // the processes that write a checkpoint together
#endif
  bool distributed() const {
    return collective != nullptr;
  }
};

/// The part of `model` that this process owns; collective: every process calls it.
LatticePart lattice_part(const ModelParts& model, const core::Collective& collective,
                         const std::int64_t* global_index);

/// XXH64 fingerprint of the model as rows in global particle order (each owned particle's
/// site, position, ply, prescriptions and bond row with global neighbour indices, surface
/// weights and mirror couplings; the groups' members by global index; the grid, the constants and
/// the groups' prescriptions): the same for any number of processes, and computed by a single
/// process with `part` = {} (collective: every process calls it).
std::uint64_t partitioned_model_fingerprint(const ModelParts& model, const LatticePart& part);

/// The model-defining part of a config text, canonical (see above). InputError for bad JSON.
std::string model_defining_json(const std::string& config_text, const std::string& file);

/// XXH64 fingerprint of the built model (everything that defines the arithmetic of a run apart
/// from the bond states and the critical stretches).
std::uint64_t model_fingerprint(const ModelParts& model);

/// XXH64 of the critical stretches (0 for an empty vector).
std::uint64_t critical_hash(const std::vector<double>& critical);

/// Identity of `model`, built from `scene` and `config_text` (the config file's contents).
ModelIdentity identify(const config::Scene& scene, const ModelParts& model,
                       const std::string& config_text, const std::vector<double>& critical);

/// Identity of a process's part (a distributed run; collective): whole-lattice counts,
/// partitioned_model_fingerprint and the critical stretches' hash of the whole lattice.
ModelIdentity identify(const config::Scene& scene, const ModelParts& model,
                       const std::string& config_text, const std::vector<double>& critical,
                       const LatticePart& part);

struct Checkpoint {
  ModelIdentity identity;
  RunState state;  // state.wall_offset = wall seconds spent up to the checkpoint
  // Read for a part (read_checkpoint with a LatticePart): the owned slices only, the state's
  // arrays 3 values per owned particle, the bond states those of the owned rows.
  std::vector<std::uint8_t> bond_state;
  std::vector<VtkSeries::Entry> vtk_entries;
  // The datasets read as slices and their stored checksums, which verify_slices checks.
  std::vector<std::pair<std::string, std::uint64_t>> slice_checksums;
};

struct CheckpointStats {
  std::uintmax_t bytes = 0;
  double seconds = 0;
};

/// Write a checkpoint atomically (temporary sibling, fsync, rename over `path`): a crash at any
/// moment leaves the previous checkpoint intact. `wall_seconds` replaces state.wall_offset.
/// RunError if the file cannot be written.
CheckpointStats write_checkpoint(const std::filesystem::path& path, const ModelIdentity& identity,
                                 const RunState& state, double wall_seconds,
                                 std::span<const std::uint8_t> bond_state,
                                 const std::vector<VtkSeries::Entry>& vtk_entries);

/// The same from every process of a distributed run into one file (parallel HDF5; collective):
/// each writes its owned slices of the per-particle and per-bond-end arrays (`state`'s arrays and
/// `bond_state` are its store's, owned first). RunError on every process if any fails.
CheckpointStats write_checkpoint(const std::filesystem::path& path, const ModelIdentity& identity,
                                 const RunState& state, double wall_seconds,
                                 std::span<const std::uint8_t> bond_state,
                                 const std::vector<VtkSeries::Entry>& vtk_entries,
                                 const LatticePart& part);

/// Read and check a checkpoint's integrity and internal consistency. InputError naming the file
/// and what is wrong: missing, not HDF5, truncated, corrupted (checksum), not a run checkpoint,
/// a newer layout, inconsistent sizes or values.
Checkpoint read_checkpoint(const std::filesystem::path& path);

/// A process's part of a checkpoint (of any number of processes, or of one): its owned slices of
/// the split arrays, unverified (no communication: an error is this process's alone), and the
/// rest whole. Then verify_slices.
Checkpoint read_checkpoint(const std::filesystem::path& path, const LatticePart& part);

/// The slices' checksums over every process (collective; the same verdict on every process):
/// InputError naming the dataset whose whole payload does not match its stored checksum.
void verify_slices(const Checkpoint& checkpoint, const LatticePart& part,
                   const std::filesystem::path& path);

/// InputError unless `checkpoint` belongs to the model `current` describes: names a checkpoint
/// of a different scene, an edited model (with the changed config keys), another program
/// version, or a model that builds differently.
void check_compatible(const Checkpoint& checkpoint, const ModelIdentity& current,
                      const std::filesystem::path& path);

/// Bond states must agree at both ends and be intact/broken; InputError otherwise.
void check_bond_states(const ModelParts& model, std::span<const std::uint8_t> bond_state,
                       const std::filesystem::path& path);

}  // namespace lpm::output
