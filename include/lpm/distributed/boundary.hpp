#pragma once
// Boundary groups of a distributed run (docs/distributed.md): loading::make_boundary for one
// process's part of the lattice. Every stored particle, ghosts included, gets its prescriptions
// (the surface correction reads them at the ghosts too); a group's members are the owned ones only,
// in global order, and its size is the global one (owned_members summed over the processes), so
// every process agrees on the per-particle force and on an empty group. No communication inside:
// an error it throws on one process only cannot leave the others waiting in a collective.
#include <cstdint>
#include <vector>

#include "lpm/config/specs.hpp"
#include "lpm/lattice/lattice.hpp"
#include "lpm/loading/boundary.hpp"

namespace lpm::distributed {

/// Each group's owned members on this process (the owned particles its region selects).
std::vector<std::int64_t> owned_members(const std::vector<config::GroupSpec>& groups,
                                        const lattice::Grid& grid,
                                        const lattice::ParticleStore& particles);

/// As loading::make_boundary, over `particles` = owned then ghosts, with `group_sizes` the groups'
/// members over every process. A force component must be spread evenly: a traction or a
/// distribution profile is refused (InputError naming the field), not distributed yet.
/// num_prescribed counts this process's owned prescribed DOFs.
loading::Boundary make_boundary(const std::vector<config::GroupSpec>& groups,
                                const lattice::Grid& grid, const lattice::ParticleStore& particles,
                                const std::vector<std::int64_t>& group_sizes);

}  // namespace lpm::distributed
