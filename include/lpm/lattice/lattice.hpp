#pragma once
// Simple-cubic sites filling the specimen, plies stacked in z (docs/theory.md §1, §6).
// The particle store is laid out as an owned chunk followed by a halo: the ghost margin of one
// process's part in a distributed run (distributed/partition.hpp), empty otherwise.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "lpm/config/specs.hpp"

namespace lpm::lattice {

struct Grid {
  double radius = 0;
  int nx = 0, ny = 0, nz = 0;  // sites per direction
  double spacing() const { return 2.0 * radius; }
  /// Reference coordinate of lattice index i along any axis: cell centres (i + ½)·2R.
  double coordinate(int i) const { return (i + 0.5) * spacing(); }
};

struct PlyLayers {
  int first_layer = 0, num_layers = 0;
};

/// Whole number of spacings in `extent`, or InputError naming `what`.
int whole_spacings(double extent, double spacing, const std::string& what);

/// The grid of a specimen `length` × `width` with particle radius `radius`, plies of the given
/// thicknesses stacked bottom to top, with one PlyLayers per ply. Throws InputError (naming the
/// config field) when a dimension or ply thickness is not a whole number of particle spacings.
Grid make_grid(double radius, double length, double width, const std::vector<double>& ply_thickness,
               std::vector<PlyLayers>& plies, std::vector<std::string>& warnings);

struct ParticleStore {
  std::size_t num_owned = 0;
  std::size_t num_halo = 0;        // ghosts of a distributed run's part; 0 otherwise
  std::vector<std::int32_t> site;  // 3 per particle: lattice indices (i, j, k)
  std::vector<double> position;    // 3 per particle: reference position
  std::vector<std::uint8_t> ply;   // ply index (bottom ply = 0)
  std::size_t size() const { return num_owned + num_halo; }
};

/// Fill the specimen with sites, skipping those inside holes. Particles are ordered with the
/// shortest axis varying fastest, so a particle's bond partners are close in memory.
ParticleStore fill_specimen(const Grid& grid, const std::vector<PlyLayers>& plies,
                            const std::vector<config::CutoutSpec>& cutouts);

/// The axis that varies slowest in fill_specimen's order: the longest one (the first on a tie).
/// A range of its lattice planes is a contiguous range of the particle order.
int slowest_axis(const Grid& grid);

/// Particles in each lattice plane across the slowest axis (sites not removed by a hole), in
/// order: the partition of a distributed run (docs/distributed.md) reads the particle order from
/// it without building the lattice.
std::vector<std::int64_t> particles_per_plane(const Grid& grid,
                                              const std::vector<config::CutoutSpec>& cutouts);

/// fill_specimen restricted to the planes [first_plane, end_plane) across the slowest axis: the
/// same particles, in the same order, as that stretch of the whole store.
ParticleStore fill_specimen(const Grid& grid, const std::vector<PlyLayers>& plies,
                            const std::vector<config::CutoutSpec>& cutouts, int first_plane,
                            int end_plane);

}  // namespace lpm::lattice
