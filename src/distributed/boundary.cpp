#include "lpm/distributed/boundary.hpp"

#include <sstream>

#include "lpm/core/error.hpp"

namespace lpm::distributed {

std::vector<std::int64_t> owned_members(const std::vector<config::GroupSpec>& specs,
                                        const lattice::Grid& grid,
                                        const lattice::ParticleStore& particles) {
  std::vector<std::int64_t> count;
  for (const auto& spec : specs)
    count.push_back(
        static_cast<std::int64_t>(loading::select_region(spec.region, grid, particles).size()));
  return count;
}

loading::Boundary make_boundary(const std::vector<config::GroupSpec>& specs,
                                const lattice::Grid& grid, const lattice::ParticleStore& particles,
                                const std::vector<std::int64_t>& group_sizes) {
  const std::size_t n = particles.size();
  // select_region looks at the owned particles: let it see the ghosts as well.
  lattice::ParticleStore everything = particles;
  everything.num_owned = n;
  everything.num_halo = 0;
  loading::Boundary bc;
  bc.dof_kind.assign(3 * n, loading::kFree);
  bc.prescribed_displacement.assign(3 * n, 0.0);
  bc.applied_force.assign(3 * n, 0.0);
  std::vector<int> owner(3 * n, -1);  // which group prescribes a DOF
  std::int64_t owned_prescribed = 0;
  for (std::size_t g = 0; g < specs.size(); ++g) {
    const auto& spec = specs[g];
    const std::string where = "boundary[" + std::to_string(g) + "] (group \"" + spec.name + "\")";
    const auto selected = loading::select_region(spec.region, grid, everything);
    loading::Group group{spec.name, {}, spec.prescription, spec.value};
    for (const auto p : selected)
      if (static_cast<std::size_t>(p) < particles.num_owned) group.members.push_back(p);
    const std::int64_t members = group_sizes.at(g);
    if (members == 0) {
      throw InputError(
          "boundary[" + std::to_string(g) + "].region (group \"" + spec.name +
          "\"): selects no particle; check the face/layers or the box corners against the "
          "specimen (particles sit at (i + 1/2)·2R)");
    }
    for (int a = 0; a < 3; ++a) {
      if (spec.prescription[a] == config::Prescription::none) continue;
      if (spec.prescription[a] == config::Prescription::force &&
          (spec.traction[a] || !spec.distribution.is_uniform()))
        throw InputError(where + (spec.traction[a] ? ".traction" : ".distribution") +
                         ": a distributed run spreads a force evenly over the group only, so far "
                         "(docs/distributed.md); give a total \"force\" without a distribution, or "
                         "run the scene on one process");
      const double per_particle = spec.value[a] / static_cast<double>(members);
      for (const auto p : selected) {
        const std::size_t dof = 3 * static_cast<std::size_t>(p) + a;
        if (owner[dof] >= 0)
          loading::throw_prescribed_twice(g, spec, a, particles, p, specs[owner[dof]]);
        owner[dof] = static_cast<int>(g);
        if (spec.prescription[a] == config::Prescription::displacement) {
          bc.dof_kind[dof] = loading::kPrescribed;
          bc.prescribed_displacement[dof] = spec.value[a];
          if (static_cast<std::size_t>(p) < particles.num_owned) ++owned_prescribed;
        } else {
          bc.applied_force[dof] = per_particle;
          bc.any_applied_force = bc.any_applied_force || per_particle != 0.0;
        }
      }
    }
    bc.groups.push_back(std::move(group));
  }
  bc.num_prescribed = static_cast<std::size_t>(owned_prescribed);
  return bc;
}

}  // namespace lpm::distributed
