#pragma once
// Particle snapshots of a run state for ParaView (docs/cli.md "Output directory", vtk/): the point
// data a user asked for in output.fields, computed from the model's parts (output/model_parts.hpp)
// and a displacement field, and written with write_vtu. Every field is a pure function of (model
// incl. bond states, displacement), so a resumed run writes the same bytes as an uninterrupted
// one.
//
// Point data (only the fields listed in output.fields are computed):
//   displacement      Float64 ×3
//   damage            Float64: broken bond ends / bond ends of the particle (0 for no bonds;
//                     bonds a notch removed are not bonds, so they do not count)
//   damage_by_family  four Float64 arrays damage_fibre, damage_matrix, damage_shear,
//                     damage_interface: broken fraction of the particle's bonds of that damage
//                     group (failure::damage_group), 0 where the particle has none of them
//   ply               UInt8: ply index, bottom ply = 0
//   stress            Float64 ×6, VTK's symmetric order xx, yy, zz, xy, yz, xz: bond virial
//                     (docs/theory.md §7, forces::virial_stress)
// Points are the current positions (reference + displacement). With output.broken_bonds, every
// broken bond (pair) is a VTK_LINE cell after the per-particle vertices.
//
// A snapshot holds the particles the process owns (particles.num_owned: all of them in a
// single-process run). A distributed run writes one such file per process, a piece, and a .pvtu
// that lists them (docs/distributed.md, "VTK snapshots"); its ghosts are read, never written.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "lpm/config/specs.hpp"
#include "lpm/output/model_parts.hpp"
#include "lpm/output/vtk.hpp"

namespace lpm::output {

/// Current positions: reference position + displacement, 3 per particle.
std::vector<double> current_positions(const ModelParts& model,
                                      std::span<const double> displacement);

/// Broken fraction of each particle's bond ends.
std::vector<double> damage(const ModelParts& model);

/// Broken fraction per damage group, group-major: result[g * num_particles + i].
std::vector<double> damage_by_family(const ModelParts& model);

/// Broken bonds as point index pairs (i < j), in particle order.
std::vector<std::int32_t> broken_bond_lines(const ModelParts& model);

/// Bond-virial stress, 6 per particle in VTK's order (xx, yy, zz, xy, yz, xz). `shell_sums`
/// (forces::kShellSumStride per particle) must belong to `displacement`; nullptr computes them.
std::vector<double> stress_vtk_order(const ModelParts& model, std::span<const double> displacement,
                                     const double* shell_sums);

/// Names of the point-data arrays write_snapshot writes for `fields`, in order.
std::vector<std::string> snapshot_array_names(const std::vector<std::string>& fields);

struct SnapshotStats {
  std::uintmax_t bytes = 0;
  double seconds = 0;
  /// The point-data arrays written, in order (their data pointers null): what a .pvtu over
  /// pieces declares (write_pvtu).
  std::vector<VtkPointArray> arrays;
};

/// Compute the fields in `output.fields` (plus broken-bond lines if output.broken_bond_lines)
/// and write them to `path` atomically; `time` becomes the FieldData TimeValue. `shell_sums` as
/// for stress_vtk_order (only used when "stress" is asked for).
SnapshotStats write_snapshot(const std::filesystem::path& path, const ModelParts& model,
                             std::span<const double> displacement, double time,
                             const config::OutputSpec& output, const double* shell_sums = nullptr);

/// File name of the snapshot of `increment`: snapshot_NNNNNN.vtu (six digits, more if needed).
std::string snapshot_file_name(int increment);

/// The same snapshot as pieces: snapshot_NNNNNN.pvtu, and the piece of process `rank`,
/// snapshot_NNNNNN_pRRRR.vtu (four digits, more if needed).
std::string partitioned_snapshot_file_name(int increment);
std::string snapshot_piece_file_name(int increment, int rank);

}  // namespace lpm::output
