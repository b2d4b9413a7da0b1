#include "lpm/loading/boundary.hpp"

#include <algorithm>
#include <sstream>

#include "lpm/core/error.hpp"

namespace lpm::loading {

namespace {

std::vector<std::int32_t> select_among(const config::RegionSpec& region, const lattice::Grid& grid,
                                       const lattice::ParticleStore& particles, std::size_t count) {
  std::vector<std::int32_t> members;
  const int n[3] = {grid.nx, grid.ny, grid.nz};
  const double tol = 1e-9 * grid.spacing();
  for (std::size_t i = 0; i < count; ++i) {
    bool in = false;
    if (region.kind == config::RegionSpec::Kind::face) {
      const int k = particles.site[3 * i + region.axis];
      in = region.side == 0 ? k < region.layers : k >= n[region.axis] - region.layers;
    } else {
      in = true;
      for (int a = 0; a < 3; ++a) {
        const double x = particles.position[3 * i + a];
        if (x < region.lo[a] - tol || x > region.hi[a] + tol) in = false;
      }
    }
    if (in) members.push_back(static_cast<std::int32_t>(i));
  }
  return members;
}

}  // namespace

std::vector<std::int32_t> select_region(const config::RegionSpec& region, const lattice::Grid& grid,
                                        const lattice::ParticleStore& particles) {
  return select_among(region, grid, particles, particles.num_owned);
}

std::vector<std::int32_t> select_region_stored(const config::RegionSpec& region,
                                               const lattice::Grid& grid,
                                               const lattice::ParticleStore& particles) {
  return select_among(region, grid, particles, particles.size());
}

namespace {

// A traction acts on a surface: the members must form one lattice plane (each gets one cell face).
void check_single_layer(const config::GroupSpec& spec, const std::vector<std::int32_t>& members,
                        const lattice::ParticleStore& particles, const std::string& where) {
  if (spec.region.kind == config::RegionSpec::Kind::face) {
    if (spec.region.layers != 1)
      throw InputError(
          where + ": a traction acts on a surface; give the face region \"layers\": 1 (it has " +
          std::to_string(spec.region.layers) + ")");
    return;
  }
  for (int axis = 0; axis < 3; ++axis) {
    const auto k = particles.site[3 * static_cast<std::size_t>(members.front()) + axis];
    if (std::all_of(members.begin(), members.end(), [&](std::int32_t p) {
          return particles.site[3 * static_cast<std::size_t>(p) + axis] == k;
        }))
      return;
  }
  throw InputError(
      where +
      ": a traction acts on a surface, but the box selects particles in more than one lattice "
      "plane along each of x, y and z; make it one particle layer thick (or use \"force\", a "
      "total, with a \"distribution\")");
}

}  // namespace

void throw_prescribed_twice(std::size_t g, const config::GroupSpec& spec, int axis,
                            const lattice::ParticleStore& particles, std::int32_t p,
                            const config::GroupSpec& other) {
  static constexpr char kAxis[] = {'x', 'y', 'z'};
  const auto i = static_cast<std::size_t>(p);
  std::ostringstream msg;
  msg << "boundary[" << g << "] (group \"" << spec.name << "\"): component " << kAxis[axis]
      << " of particle at (" << particles.position[3 * i] << ", " << particles.position[3 * i + 1]
      << ", " << particles.position[3 * i + 2] << ") is already prescribed by group \""
      << other.name << "\"; two groups must not prescribe the same component of one particle";
  throw InputError(msg.str());
}

Boundary make_boundary(const std::vector<config::GroupSpec>& specs, const lattice::Grid& grid,
                       const lattice::ParticleStore& particles) {
  const std::size_t n = particles.size();
  Boundary bc;
  bc.dof_kind.assign(3 * n, kFree);
  bc.prescribed_displacement.assign(3 * n, 0.0);
  bc.applied_force.assign(3 * n, 0.0);
  std::vector<int> owner(3 * n, -1);  // which group prescribes a DOF
  for (std::size_t g = 0; g < specs.size(); ++g) {
    const auto& spec = specs[g];
    Group group{spec.name, select_region(spec.region, grid, particles), spec.prescription,
                spec.value};
    if (group.members.empty()) {
      throw InputError(
          "boundary[" + std::to_string(g) + "].region (group \"" + spec.name +
          "\"): selects no particle; check the face/layers or the box corners against the "
          "specimen (particles sit at (i + 1/2)·2R)");
    }
    const std::string where = "boundary[" + std::to_string(g) + "] (group \"" + spec.name + "\")";
    for (int a = 0; a < 3; ++a) {
      if (spec.prescription[a] == config::Prescription::none) continue;
      const double per_particle = spec.value[a] / static_cast<double>(group.members.size());
      // Per-member forces of a force component that is not spread evenly.
      std::vector<double> share;
      if (spec.prescription[a] == config::Prescription::force &&
          (spec.traction[a] || !spec.distribution.is_uniform())) {
        if (spec.traction[a])
          check_single_layer(spec, group.members, particles, where + ".traction");
        share.resize(group.members.size());
        double sum = 0;
        for (std::size_t m = 0; m < share.size(); ++m) {
          const std::size_t p = static_cast<std::size_t>(group.members[m]);
          share[m] =
              spec.distribution.evaluate(particles.position[3 * p], particles.position[3 * p + 1]);
          sum += share[m];
        }
        if (spec.traction[a]) {
          const double area = grid.spacing() * grid.spacing();
          double total = 0;
          for (auto& s : share) {
            s *= spec.value[a] * area;
            total += s;
          }
          group.value[a] = total;
        } else {
          if (!(sum > 0)) {
            std::ostringstream msg;
            msg << where << ".distribution: the " << config::profile_name(spec.distribution.profile)
                << " profile sums to " << sum << " over the group's " << group.members.size()
                << " particles, so the total force cannot be distributed in proportion to it; "
                   "check \"span\" and "
                   "\"origin\" against the region (the profile is evaluated at each particle's "
                   "reference (x, y))";
            throw InputError(msg.str());
          }
          for (auto& s : share) s *= spec.value[a] / sum;
        }
        group.distributed[a] = !spec.distribution.is_uniform();
      }
      for (std::size_t m = 0; m < group.members.size(); ++m) {
        const auto p = group.members[m];
        const std::size_t dof = 3 * static_cast<std::size_t>(p) + a;
        if (owner[dof] >= 0)
          loading::throw_prescribed_twice(g, spec, a, particles, p, specs[owner[dof]]);
        owner[dof] = static_cast<int>(g);
        if (spec.prescription[a] == config::Prescription::displacement) {
          bc.dof_kind[dof] = kPrescribed;
          bc.prescribed_displacement[dof] = spec.value[a];
          ++bc.num_prescribed;
        } else {
          const double f = share.empty() ? per_particle : share[m];
          bc.applied_force[dof] = f;
          bc.any_applied_force = bc.any_applied_force || f != 0.0;
        }
      }
    }
    bc.groups.push_back(std::move(group));
  }
  return bc;
}

}  // namespace lpm::loading
