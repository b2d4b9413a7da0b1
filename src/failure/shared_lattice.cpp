#include "lpm/failure/shared_lattice.hpp"

#include <algorithm>
#include <cstddef>
#include <iterator>

namespace lpm::failure {

namespace {

std::size_t num_stored(const bonds::BondTable& bonds) {
  return bonds.row_begin.size() - 1;
}

std::int64_t global_of(const SharedLattice& shared, std::size_t i) {
  return shared.global_index ? shared.global_index[i] : static_cast<std::int64_t>(i);
}

/// Broken pairs of this process's owned rows counted at their lower-index end (every pair once
/// over the processes); `by_group` as well when given.
std::int64_t count_owned(const bonds::BondTable& bonds, const SharedLattice& shared,
                         const std::uint8_t* particle_ply, const std::vector<double>* ply_angle,
                         std::array<std::int64_t, kNumDamageGroups>* by_group) {
  std::int64_t broken = 0;
  for (std::size_t i = 0; i < shared.num_owned; ++i) {
    const std::int64_t gi = global_of(shared, i);
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      const auto j = static_cast<std::size_t>(bonds.neighbour[b]);
      if (bonds.state[b] == bonds::kIntact || global_of(shared, j) < gi) continue;
      ++broken;
      if (by_group)
        ++(*by_group)[static_cast<int>(damage_group(bonds, particle_ply, *ply_angle, i, b))];
    }
  }
  return broken;
}

std::int64_t total_broken(const bonds::BondTable& bonds, const SharedLattice& shared) {
  return shared.collective->sum(count_owned(bonds, shared, nullptr, nullptr, nullptr));
}

}  // namespace

void merge_bond_states(bonds::BondTable& bonds, const SharedLattice& shared) {
  if (!shared.distributed()) return;
  // One bit per direction (a row holds at most one bond per direction, bonds/directions.hpp).
  static_assert(bonds::kNumDirections <= 32);
  const std::size_t n = num_stored(bonds);
  std::vector<std::uint32_t> broken(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
      if (bonds.state[b] != bonds::kIntact) broken[i] |= std::uint32_t{1} << bonds.direction[b];
  shared.collective->merge_ghost_flags(broken.data());
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
      if ((broken[i] >> bonds.direction[b]) & 1u) bonds.state[b] = bonds::kBroken;
}

double max_ratio(BondBreaker& breaker, const forces::LatticeView& view, const double* displacement,
                 const std::vector<double>& critical, const SharedLattice& shared) {
  if (!shared.distributed()) return breaker.max_ratio(view, displacement, critical);
  // The inner ghosts' ratios are the owners' bits (the same displacements after the solver's last
  // exchange, the same critical stretches): break_batch reads them at the mate ends.
  forces::LatticeView complete = view;
  complete.num_particles = shared.num_complete;
  const double global = shared.collective->max(breaker.max_ratio(complete, displacement, critical));
  breaker.set_max_ratio(global);
  return global;
}

BreakResult break_batch(BondBreaker& breaker, bonds::BondTable& bonds, double fraction, bool cleave,
                        const SharedLattice& shared) {
  if (!shared.distributed()) return breaker.break_batch(bonds, fraction, cleave);
  const std::int64_t before = total_broken(bonds, shared);
  BreakResult result = breaker.break_batch(bonds, fraction, cleave, shared.num_owned);
  merge_bond_states(bonds, shared);
  result.broken = total_broken(bonds, shared) - before;
  return result;
}

std::int64_t remove_mechanisms(bonds::BondTable& bonds, const loading::Boundary& boundary,
                               const std::vector<std::uint8_t>& state_before,
                               const SharedLattice& shared) {
  if (!shared.distributed()) return failure::remove_mechanisms(bonds, boundary, state_before);
  const std::int64_t before = total_broken(bonds, shared);
  // Each process seeds the cluster windows from its owned particles whose bonds changed; a
  // window is the seed and its neighbours (owned or inner ghosts: complete rows, which agree after
  // the last merge), so the union over the processes of what they find is the serial set.
  std::vector<std::size_t> seeds = changed_particles(bonds, state_before, shared.num_owned);
  std::vector<std::uint8_t> snapshot;
  std::vector<std::size_t> found;
  for (;;) {
    snapshot = bonds.state;
    for (;;) {
      // One round of the per-particle rule: every mechanism found first, then their bonds
      // broken (the owned ones here; their rows are complete and agree after the last merge).
      found = planar_particles(bonds, boundary, shared.num_owned);
      if (shared.collective->sum(static_cast<std::int64_t>(found.size())) == 0) break;
      break_all_bonds(bonds, found);
      merge_bond_states(bonds, shared);
    }
    const auto planar = changed_particles(bonds, snapshot, shared.num_owned);
    std::vector<std::size_t> merged;
    std::set_union(seeds.begin(), seeds.end(), planar.begin(), planar.end(),
                   std::back_inserter(merged));
    found = cluster_mechanisms(bonds, boundary, merged);
    if (shared.collective->sum(static_cast<std::int64_t>(found.size())) == 0) break;
    snapshot = bonds.state;
    break_all_bonds(bonds, found);
    merge_bond_states(bonds, shared);
    seeds = changed_particles(bonds, snapshot, shared.num_owned);
  }
  return total_broken(bonds, shared) - before;
}

std::vector<std::uint8_t> detached_particles(const bonds::BondTable& bonds,
                                             const loading::Boundary& boundary,
                                             const SharedLattice& shared) {
  const std::size_t n = num_stored(bonds);
  if (!shared.distributed()) return failure::detached_particles(bonds, boundary, n);
  std::vector<std::uint32_t> attached(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (loading::has_prescribed_dof(boundary, i)) attached[i] = 1;
  std::vector<std::size_t> stack;
  std::int64_t reached = -1;
  for (;;) {
    // Flood fill over this part's intact bonds from everything known to be attached (an outer
    // ghost's row lacks its bonds beyond the part: what it misses, its owner reaches).
    for (std::size_t i = 0; i < n; ++i)
      if (attached[i]) stack.push_back(i);
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
        const auto j = static_cast<std::size_t>(bonds.neighbour[b]);
        if (bonds.state[b] == bonds::kIntact && !attached[j]) {
          attached[j] = 1;
          stack.push_back(j);
        }
      }
    }
    shared.collective->merge_ghost_flags(attached.data());
    // A round that reaches no new owned particle anywhere reached no new ghost either (a ghost's
    // label is its owner's): the labels are closed under the bonds of every part, i.e. final.
    std::int64_t owned = 0;
    for (std::size_t i = 0; i < shared.num_owned; ++i) owned += attached[i];
    const std::int64_t total = shared.collective->sum(owned);
    if (total == reached) break;
    reached = total;
  }
  std::vector<std::uint8_t> detached(n);
  for (std::size_t i = 0; i < n; ++i) detached[i] = attached[i] ? 0 : 1;
  return detached;
}

BrokenBonds count_broken(const bonds::BondTable& bonds, const std::uint8_t* particle_ply,
                         const std::vector<double>& ply_angle, const SharedLattice& shared) {
  BrokenBonds result;
  if (!shared.distributed()) {
    // Over every particle: the whole lattice's rows, each pair at its lower index.
    SharedLattice whole;
    whole.num_owned = num_stored(bonds);
    result.total = count_owned(bonds, whole, particle_ply, &ply_angle, &result.by_group);
    return result;
  }
  result.total = shared.collective->sum(
      count_owned(bonds, shared, particle_ply, &ply_angle, &result.by_group));
  for (auto& g : result.by_group) g = shared.collective->sum(g);
  return result;
}

}  // namespace lpm::failure
