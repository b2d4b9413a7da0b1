#pragma once
// Bonds as compressed rows: particle i owns bond ends row_begin[i] .. row_begin[i+1]-1, a full
// list (bond ij is stored at i and at j) so each particle only ever writes its own force.
// Per bond end, structure of arrays: neighbour, direction (which gives shell and, through the
// per-ply tables, family and constants) and state.
#include <cstdint>
#include <vector>

#include "lpm/bonds/directions.hpp"
#include "lpm/config/specs.hpp"
#include "lpm/lattice/lattice.hpp"

namespace lpm::bonds {

inline constexpr std::uint8_t kIntact = 0;
inline constexpr std::uint8_t kBroken = 1;

struct BondTable {
  std::vector<std::uint32_t> row_begin;  // num_particles + 1
  std::vector<std::int32_t> neighbour;
  std::vector<std::uint8_t> direction;  // index into kDirections
  std::vector<std::uint8_t> state;      // kIntact / kBroken; both ends always agree
  // Surface correction weights (empty = none): bit 0 set = this end counts twice, bit 1 = the mate
  // end does (so a kernel reads both from its own row). Fixed at build time: cracks never change
  // it.
  std::vector<std::uint8_t> weight;

  std::size_t num_bond_ends() const { return neighbour.size(); }
  /// Index of the bond end at particle j = neighbour[b] that points back to i (the "mate").
  std::uint32_t mate(std::uint32_t b) const;
};

/// Find bonds with a cell-linked list (distance within each shell's rest length), then drop the
/// bonds whose segment crosses a notch (through the thickness, or where the crossing point lies in
/// the notch's z range) or a delamination. Rows are sorted by direction (deterministic).
BondTable build_bonds(const lattice::Grid& grid, const lattice::ParticleStore& particles,
                      const std::vector<config::CutoutSpec>& cutouts);

/// Surface correction: a bond end b at particle i (direction d) counts twice when the lattice site
/// at x_i − ξ_d, the collinear opposite neighbour, is off the specimen or removed by a hole. Under
/// a homogeneous strain every such particle then has the bulk energy density (each missing bond is
/// replaced by its collinear twin, which has the same elongation), so flat free faces neither
/// soften nor relax. Not compensated: bonds removed by notches or delaminations (pre-cracks), and
/// bond ends of a particle whose displacement is prescribed along an axis the bond has a component
/// on (`prescribed_axes` bit a, one byte per particle; e.g. a grip face): there the twin would act
/// in series with the load path and stiffen it (a grip particle's outer half-cell is in the grip).
void apply_surface_correction(BondTable& bonds, const lattice::Grid& grid,
                              const lattice::ParticleStore& particles,
                              const std::vector<std::uint8_t>& prescribed_axes);

/// Number of bonds (pairs) a notch removes, for the summary.
std::size_t count_pairs(const BondTable& bonds);

/// Per-ply constants by direction: k[ply * 18 + d], T[ply * 18 + d] (docs/theory.md §5: each bond
/// end uses its own particle's ply). Rest length per shell.
struct BondConstants {
  int num_plies = 0;
  std::vector<double> k, T;
  double rest_length[kNumShells] = {0, 0};
  double offset[kNumDirections][3] = {};  // reference bond vector of each direction
  bool nonlocal = true;                   // false when every T vanishes (Cauchy material)
  double k_at(int ply, int d) const {
    return k[static_cast<std::size_t>(ply) * kNumDirections + d];
  }
  double T_at(int ply, int d) const {
    return T[static_cast<std::size_t>(ply) * kNumDirections + d];
  }
};

BondConstants make_bond_constants(double radius,
                                  const std::vector<material::SpringConstants>& ply_springs,
                                  const std::vector<double>& ply_angles);

}  // namespace lpm::bonds
