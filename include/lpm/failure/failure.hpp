#pragma once
// Progressive failure by critical bond stretch (docs/theory.md §8–§9): per-bond-end critical
// stretches from the plies' (and the interface's) failure data, and the breaking step.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "lpm/bonds/bond_table.hpp"
#include "lpm/failure/criterion.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/loading/boundary.hpp"
#include "lpm/material/spring_constants.hpp"

namespace lpm::failure {

/// Which kind of damage a bond represents (for diagnostics and output).
enum class DamageGroup : std::uint8_t { fibre = 0, matrix = 1, shear = 2, interface = 3 };
inline constexpr int kNumDamageGroups = 4;
const char* damage_group_name(DamageGroup g);

/// What the failure layer needs of one ply of the stack (not the scene, not the model): its angle
/// about z, its elastic and spring constants, and its material's failure criterion (if any) and
/// name (for messages).
struct PlyFailure {
  double angle = 0;  // degrees
  PlyProperties properties;
  std::optional<Criterion> criterion;
  std::string material_name;
};

/// The failure data of a run: the plies, the interface criterion, the lattice radius (the energy
/// calibration depends on it through the spring constants) and the strength scatter.
struct FailureInputs {
  std::vector<PlyFailure> plies;
  std::optional<Criterion> interface;
  double radius = 0;
  double scatter = 0;  // coefficient of variation
  std::uint64_t seed = 1;
  // A distributed run's part: each stored particle's index in the whole lattice's order, which
  // keys the scatter (the same draw per bond on any number of processes); null: the store's own.
  const std::int64_t* global_index = nullptr;
};

/// Damage group of bond end b at particle i: interface if it joins two plies, else by its family
/// in i's ply (a1 fibre; a2, a3 matrix; diagonals shear). `particle_ply`: ply index per particle;
/// `ply_angle`: degrees per ply.
DamageGroup damage_group(const bonds::BondTable& bonds, const std::uint8_t* particle_ply,
                         const std::vector<double>& ply_angle, std::size_t i, std::uint32_t b);

/// Critical stretch of every bond end (0 for a bond that cannot break). Each end gets the value of
/// its family in its own ply; a bond that joins two plies uses the interface criterion if given.
/// With scatter > 0 each bond's value is multiplied by a deterministic factor 1 + cov·N(0,1)
/// (clipped to [0.2, 1.8]) drawn from (seed, bond) — the same for both ends and any thread count.
/// `no_fail` (per particle, or empty): bonds with an end there never break.
std::vector<double> critical_stretches(const bonds::BondTable& bonds,
                                       const std::vector<std::uint8_t>& particle_ply,
                                       const std::vector<std::uint8_t>& no_fail,
                                       const FailureInputs& inputs);

/// For a run with failure enabled: throws InputError, naming the material and the ply, if a ply's
/// material has no failure criterion.
void check_failure_data(const FailureInputs& inputs);

/// Particles no longer connected (through intact bonds) to any particle with a prescribed
/// displacement: loose fragments and single detached particles (1 = detached). The solver freezes
/// them, so they neither pollute the residual nor drift as free rigid bodies.
std::vector<std::uint8_t> detached_particles(const bonds::BondTable& bonds,
                                             const loading::Boundary& boundary,
                                             std::size_t num_particles);

/// A particle whose intact bonds all lie in one plane or on one line (their directions do not
/// span 3-D) is a mechanism of the lattice: no bond resists its motion normal to them, so the
/// linearised stiffness is singular there and only the tension of its remaining bonds holds it.
/// Such particles are left by cracks and delaminations (a particle on a delaminated face whose
/// last out-of-plane bonds broke); Newton's steps are largest on them and zig-zag
/// (docs/solvers.md, "Mechanisms"). This removes them: every remaining bond of such a particle
/// breaks (both ends), in rounds until no particle is left in that state (a removal can leave a
/// neighbour planar). Particles with a prescribed DOF are kept (the support holds them). Each
/// round first finds all such particles, then breaks their bonds, so the result does not depend
/// on the order of the particles. Returns the number of bonds (pairs) broken.
std::int64_t remove_mechanisms(bonds::BondTable& bonds, const loading::Boundary& boundary);

/// True if the intact bonds of particle i do not span three dimensions (and it has some).
bool is_mechanism(const bonds::BondTable& bonds, std::size_t i);

/// The particles among the first `count` without a prescribed DOF for which is_mechanism holds
/// (ascending): one round of remove_mechanisms.
std::vector<std::size_t> planar_particles(const bonds::BondTable& bonds,
                                          const loading::Boundary& boundary, std::size_t count);

/// Particles of a cluster mechanism may keep at most this many intact bonds (half of the 18
/// directions: an edge particle of an intact box keeps 9).
inline constexpr int kClusterWeakBonds = 9;

/// The particles that can move without stretching any intact bond (the kernel of the linearised
/// bond elongations, docs/solvers.md "Cluster mechanisms") within the window of `seed`: the seed
/// and its intact-bond neighbours, those of them that have at most kClusterWeakBonds intact bonds
/// and no prescribed DOF, everything else held fixed. Holding the rest fixed makes the test sound:
/// a motion found here, extended by zero, moves the whole lattice without stretching a bond. The
/// window needs only the rows of the seed and its neighbours (complete for an owned particle's
/// neighbours in a distributed run too). Nothing when the window is rigid or the seed is not weak.
/// Merges into `members` (sorted, no duplicates) and returns how many it added.
std::size_t cluster_mechanism(const bonds::BondTable& bonds, const loading::Boundary& boundary,
                              std::size_t seed, std::vector<std::size_t>& members);

/// The union of cluster_mechanism over `seeds` (sorted).
std::vector<std::size_t> cluster_mechanisms(const bonds::BondTable& bonds,
                                            const loading::Boundary& boundary,
                                            const std::vector<std::size_t>& seeds);

/// Break every intact bond (both ends) of the given particles; returns the pairs broken.
std::int64_t break_all_bonds(bonds::BondTable& bonds, const std::vector<std::size_t>& particles);

/// Particles among the first `count` with a bond whose state differs from `state_before`
/// (ascending).
std::vector<std::size_t> changed_particles(const bonds::BondTable& bonds,
                                           const std::vector<std::uint8_t>& state_before,
                                           std::size_t count);

/// remove_mechanisms, then the cluster rule: around every particle whose bonds changed since
/// `state_before`, the particles of a window that can move without stretching a bond
/// (cluster_mechanism) lose all their bonds, like planar particles, and are frozen as detached.
/// Rounds (the per-particle rule, then the windows around the particles the last round changed)
/// repeat until neither finds anything; each round finds first, then breaks, so the result does
/// not depend on the order. A new mechanism always has a particle whose bonds changed (else it was
/// one before), so seeding from them finds what a scan of every particle would, within the
/// window's reach. Returns the number of bonds (pairs) broken.
std::int64_t remove_mechanisms(bonds::BondTable& bonds, const loading::Boundary& boundary,
                               const std::vector<std::uint8_t>& state_before);

struct BreakResult {
  double max_ratio = 0;     // largest stretch / critical stretch over intact bonds in tension
  std::int64_t broken = 0;  // bonds (pairs) broken in this call
};

/// Scratch for the ratio pass (allocate once).
class BondBreaker {
 public:
  explicit BondBreaker(std::size_t num_bond_ends) : ratio_(num_bond_ends, 0.0) {}
  /// Largest stretch ratio over intact bonds (no change to the bonds).
  double max_ratio(const forces::LatticeView& view, const double* displacement,
                   const std::vector<double>& critical);
  /// Break every bond whose ratio is >= 1 and >= fraction · max_ratio (both ends). Call after
  /// max_ratio(). With `cleave`, a broken axial (nearest-neighbour) bond i–j also severs the
  /// diagonals of i and of j that cross the same mid-plane: the crack face it opens cuts them.
  /// Without it, a uniform field breaks the axial bonds everywhere while the much stronger
  /// diagonals keep carrying load (diffuse softening instead of a crack).
  /// `rows`: only the bonds of the first `rows` particles are decided (a distributed run's owned
  /// ones, failure/shared_lattice.hpp); their mate ends are written wherever they are.
  BreakResult break_batch(bonds::BondTable& bonds, double fraction, bool cleave,
                          std::size_t rows = SIZE_MAX);
  /// A distributed run (failure/shared_lattice.hpp): the largest ratio over every process, in
  /// place of this process's, for break_batch.
  void set_max_ratio(double largest) { last_max_ = largest; }

 private:
  std::vector<double> ratio_;
  std::vector<std::uint32_t> cleaved_;
  double last_max_ = 0;
};

}  // namespace lpm::failure
