#pragma once
// The failure protocol on a lattice split over processes (docs/distributed.md, "Failure across
// processes"): the steps of app::Simulation's break cascade — the most critical ratio, the batch
// of bonds to break, the mechanism rounds, the detached fragments and the broken-bond counts —
// on one process's part (owned particles, then the ghost margin), agreed with the other processes
// through core::Collective so that every process holds the bond states the single-process engine
// holds for the same particles. Without a collective every function is the single-process one
// (failure/failure.hpp), called unchanged.
//
// The rule that makes it work: every process decides only what its owned particles' complete rows
// decide (a ratio needs both ends, and every bond partner of an owned particle is owned or an
// inner ghost, whose row is complete), writes both ends as the single-process code does, and then
// merges the bond states: a bond is broken on every copy once any process broke it on any copy
// (core::Collective::merge_ghost_flags on one bit per direction and particle). Each step's result
// is a set (the bonds over a threshold, the particles that are mechanisms, the particles reachable
// from a support), which the serial code computes in an order it does not depend on; the union of
// the processes' shares is that set.
#include <array>
#include <cstdint>
#include <vector>

#include "lpm/bonds/bond_table.hpp"
#include "lpm/core/collective.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/loading/boundary.hpp"

namespace lpm::failure {

/// How a model's particles are shared with other processes. `collective` null: the whole lattice
/// is in this process (the other fields are then unused).
struct SharedLattice {
  const core::Collective* collective = nullptr;
  const std::int64_t* global_index = nullptr;  // per stored particle: its index in the whole order
  std::size_t num_owned = 0;                   // the owned particles come first in the store
  std::size_t num_complete = 0;  // owned and inner ghosts: rows holding every bond partner
  bool distributed() const { return collective != nullptr; }
};

/// BondBreaker::max_ratio over the whole lattice: with a collective, the ratios of every complete
/// row (the inner ghosts' ends are needed by the batch) and the largest over every process, which
/// break_batch then uses (a maximum is exact: the serial value's bits).
double max_ratio(BondBreaker& breaker, const forces::LatticeView& view, const double* displacement,
                 const std::vector<double>& critical, const SharedLattice& shared);

/// BondBreaker::break_batch over the whole lattice: with a collective, each process breaks the
/// bonds of its owned rows (cross-process bonds on both of their processes alike, and the cleaved
/// diagonals at both ends), then the states are merged; `broken` counts pairs over every process.
/// Call after max_ratio.
BreakResult break_batch(BondBreaker& breaker, bonds::BondTable& bonds, double fraction, bool cleave,
                        const SharedLattice& shared);

/// failure::remove_mechanisms (with the cluster rule, seeded by the changes since
/// `state_before`) over the whole lattice: with a collective, each round finds the mechanisms
/// among the owned particles (and the cluster windows of the owned seeds), breaks their bonds and
/// merges the states; the rounds end on every process together when no process found one. Bonds
/// (pairs) broken over every process.
std::int64_t remove_mechanisms(bonds::BondTable& bonds, const loading::Boundary& boundary,
                               const std::vector<std::uint8_t>& state_before,
                               const SharedLattice& shared);

/// failure::detached_particles over the whole lattice, for every stored particle: with a
/// collective, a label propagation — a flood fill from the supports in each process's part, the
/// reached labels merged, repeated until no process reaches a new owned particle.
std::vector<std::uint8_t> detached_particles(const bonds::BondTable& bonds,
                                             const loading::Boundary& boundary,
                                             const SharedLattice& shared);

/// Broken bonds (pairs) over the whole lattice, in total and by failure::damage_group: each pair
/// counted once, at its end with the lower index in the whole order (the serial count's end).
struct BrokenBonds {
  std::int64_t total = 0;
  std::array<std::int64_t, kNumDamageGroups> by_group{};
};
BrokenBonds count_broken(const bonds::BondTable& bonds, const std::uint8_t* particle_ply,
                         const std::vector<double>& ply_angle, const SharedLattice& shared);

/// Make every copy of a particle's bond states the union of the processes' (a bond broken on any
/// copy is broken on all). No-op without a collective.
void merge_bond_states(bonds::BondTable& bonds, const SharedLattice& shared);

}  // namespace lpm::failure
