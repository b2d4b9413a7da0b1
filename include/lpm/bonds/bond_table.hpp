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

/// The "mirror" free-face rule (docs/surface_correction.md): a missing bond d of a particle is
/// replaced by a ghost whose half elongation is the mean of those of a few present bond ends of the
/// same particle (its collinear opposite −d and its mirror image across the face). The ghost's
/// energy ½k(Σ a_c δl_c)² gives every partner end c a local weight 1 + Σ a_c², a shell-sum weight
/// 1 + Σ a_c and cross couplings k Σ a_b a_c δl_b δl_c with the other partners (summed over the
/// ghosts the end takes part in). Stored per "slot" = partner end; slot 0 is the neutral slot of
/// every other bond end (weights 1, no couplings), so a kernel can read its slot unconditionally.
struct FaceGhosts {
  std::vector<std::uint32_t> slot;         // per bond end: its slot (0 = none)
  std::vector<std::uint32_t> mate_slot;    // per bond end: the slot of its mate end
  std::vector<double> local_weight;        // per slot: 1 + Σ a²
  std::vector<double> sum_weight;          // per slot: 1 + Σ a
  std::vector<std::uint32_t> cross_begin;  // per slot + 1: into cross_end / cross_weight
  std::vector<std::uint32_t> cross_end;    // a bond end of the same particle sharing a ghost
  std::vector<double> cross_weight;        // Σ over the shared ghosts of a_b a_c
  bool empty() const { return slot.empty(); }
  std::size_t num_slots() const { return local_weight.empty() ? 0 : local_weight.size() - 1; }
};

struct BondTable {
  std::vector<std::uint32_t> row_begin;  // num_particles + 1
  std::vector<std::int32_t> neighbour;
  std::vector<std::uint8_t> direction;  // index into kDirections
  std::vector<std::uint8_t> state;      // kIntact / kBroken; both ends always agree
  // Surface correction weights (empty = none): bit 0 set = this end counts twice, bit 1 = the mate
  // end does (so a kernel reads both from its own row). Fixed at build time: cracks never change
  // it.
  std::vector<std::uint8_t> weight;
  // Mirror rule (empty = not this rule); fixed at build time like `weight`.
  FaceGhosts ghosts;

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

/// The mirror rule (docs/surface_correction.md): for every missing bond d of particle i (the site
/// x_i + ξ_d off the specimen or removed by a hole; not a bond cut by a notch or delamination, and
/// not along an axis prescribed at i, as for apply_surface_correction) a ghost made from the
/// present ones among the opposite bond −d and the mirror image of d (d with its components
/// negated along each axis a where the axial site x_i + d_a e_a is missing: the face(s) d leaves
/// through), each with weight 1 / (number present). Under a homogeneous strain with no shear
/// through the faces (ε_nt = 0, which a traction-free face of a 0/90 ply imposes) every ghost has
/// the elongation of the missing bond: face, edge and corner particles get the bulk energy, while
/// in bending the ghosts add no transverse shear energy in the outer half-cell.
void apply_mirror_correction(BondTable& bonds, const lattice::Grid& grid,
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
