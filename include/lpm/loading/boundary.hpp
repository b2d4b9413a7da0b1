#pragma once
// Boundary groups → per-degree-of-freedom prescriptions. A DOF is either free (possibly with an
// applied external force) or has a prescribed displacement; load factor λ scales both.
#include <cstdint>
#include <string>
#include <vector>

#include "lpm/config/specs.hpp"
#include "lpm/lattice/lattice.hpp"

namespace lpm::loading {

inline constexpr std::uint8_t kFree = 0;
inline constexpr std::uint8_t kPrescribed = 1;

struct Group {
  std::string name;
  std::vector<std::int32_t> members;
  std::array<config::Prescription, 3> prescription{};
  std::array<double, 3> value{};  // displacement, or the total force the members receive (λ = 1)
  std::array<bool, 3> distributed{};  // force component spread non-uniformly (see applied_force)
};

struct Boundary {
  std::vector<std::uint8_t> dof_kind;           // 3 per particle
  std::vector<double> prescribed_displacement;  // 3 per particle, at load factor 1
  std::vector<double> applied_force;            // 3 per particle, at load factor 1
  std::vector<Group> groups;
  std::size_t num_prescribed = 0;
  bool any_applied_force = false;
};

/// True if any DOF of particle i is prescribed (a support or a grip holds it).
inline bool has_prescribed_dof(const Boundary& boundary, std::size_t i) {
  return boundary.dof_kind[3 * i] == kPrescribed || boundary.dof_kind[3 * i + 1] == kPrescribed ||
         boundary.dof_kind[3 * i + 2] == kPrescribed;
}

/// The InputError for group `g` (`spec`) prescribing component `axis` (0..2) of particle `p`,
/// which group `other` already prescribes.
[[noreturn]] void throw_prescribed_twice(std::size_t g, const config::GroupSpec& spec, int axis,
                                         const lattice::ParticleStore& particles, std::int32_t p,
                                         const config::GroupSpec& other);

/// Owned particles selected by a region (face layers are counted in lattice layers).
std::vector<std::int32_t> select_region(const config::RegionSpec& region, const lattice::Grid& grid,
                                        const lattice::ParticleStore& particles);
/// Every stored particle a region selects, a distributed part's ghosts included: for what a
/// process reads at both ends of a bond (failure.no_fail, docs/distributed.md).
std::vector<std::int32_t> select_region_stored(const config::RegionSpec& region,
                                               const lattice::Grid& grid,
                                               const lattice::ParticleStore& particles);

/// Build the prescriptions. A force component is spread over the members in proportion to the
/// group's distribution profile at their reference (x, y) (uniform: evenly) so that the members'
/// forces add up to the given total; a traction component gives each member traction × profile ×
/// (2R)², the lattice cell's face area (the group's total is then that sum). Throws InputError for
/// an empty region, for two groups that prescribe the same component of one particle, for a
/// profile that sums to ≤ 0 over the members of a force total, and for a traction on a region that
/// is not one particle layer.
Boundary make_boundary(const std::vector<config::GroupSpec>& groups, const lattice::Grid& grid,
                       const lattice::ParticleStore& particles);

}  // namespace lpm::loading
