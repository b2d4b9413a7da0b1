#include "lpm/solver/local.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <tuple>

#include "lpm/bonds/bond_table.hpp"
#include "lpm/forces/forces.hpp"

namespace lpm::solver {

namespace {
// Inexact Newton: each CG solve stops once the region's linear residual fell by this factor.
constexpr double kForcing = 0.1;
// The region is relaxed to this fraction of the whole lattice's tolerance, so that what is left of
// the residual test is the ring outside it.
constexpr double kRegionTarget = 0.1;
constexpr int kLineSearchHalvings = 4;
}  // namespace

LocalRelaxation::LocalRelaxation(Equilibrium& equilibrium)
    : equilibrium_(equilibrium),
      hop_(equilibrium.num_particles(), -1),
      force_(3 * equilibrium.num_particles(), 0.0),
      p_(3 * equilibrium.num_particles(), 0.0),
      q_(3 * equilibrium.num_particles(), 0.0),
      direction_sums_(forces::kShellSumStride * equilibrium.num_particles(), 0.0) {}

void LocalRelaxation::build_region(std::span<const std::size_t> seeds, int hops) {
  const auto& v = equilibrium_.view();
  const auto& inverse_mass = equilibrium_.inverse_masses();
  // Frozen fragments (zero mass) take no part; a particle with prescribed DOFs does, and passes
  // the region on (its free DOFs are unknowns, the others stay).
  auto frozen = [&](std::size_t i) { return inverse_mass[3 * i] == 0.0; };
  visited_.clear();
  for (std::size_t s : seeds)
    if (hop_[s] < 0 && !frozen(s)) {
      hop_[s] = 0;
      visited_.push_back(static_cast<std::int32_t>(s));
    }
  // Breadth first over intact bonds: a broken bond transmits nothing.
  for (std::size_t head = 0; head < visited_.size(); ++head) {
    const auto i = static_cast<std::size_t>(visited_[head]);
    if (hop_[i] >= hops) continue;
    for (std::uint32_t b = v.row_begin[i]; b < v.row_begin[i + 1]; ++b) {
      if (v.state[b] != bonds::kIntact) continue;
      const auto j = static_cast<std::size_t>(v.neighbour[b]);
      if (hop_[j] >= 0 || frozen(j)) continue;
      hop_[j] = hop_[i] + 1;
      visited_.push_back(static_cast<std::int32_t>(j));
    }
  }
  region_.assign(visited_.begin(), visited_.end());
  // The ring: intact-bond neighbours outside the region, held, whose shell sums the region's
  // forces read (the nonlocal term reaches them).
  const std::size_t region_size = visited_.size();
  for (std::size_t r = 0; r < region_size; ++r) {
    const auto i = static_cast<std::size_t>(visited_[r]);
    for (std::uint32_t b = v.row_begin[i]; b < v.row_begin[i + 1]; ++b) {
      if (v.state[b] != bonds::kIntact) continue;
      const auto j = static_cast<std::size_t>(v.neighbour[b]);
      if (hop_[j] >= 0) continue;
      hop_[j] = hops + 1;
      visited_.push_back(static_cast<std::int32_t>(j));
    }
  }
  with_ring_.assign(visited_.begin(), visited_.end());
  for (std::int32_t i : visited_) hop_[static_cast<std::size_t>(i)] = -1;
  // Ascending order: memory locality, and the fixed order of the region's sums.
  std::sort(region_.begin(), region_.end());
  std::sort(with_ring_.begin(), with_ring_.end());
  residual_.resize(3 * region_.size());
  step_.resize(3 * region_.size());
  cg_residual_.resize(3 * region_.size());
  preconditioned_.resize(3 * region_.size());
  start_.resize(3 * region_.size());
}

double LocalRelaxation::evaluate_region(const std::vector<double>& u, double load_factor) {
  forces::internal_forces_on(equilibrium_.view(), with_ring_, region_, u.data(),
                             equilibrium_.shell_sums().data(), force_.data());
  const auto& fext = equilibrium_.boundary().applied_force;
  double sum = 0;
  for (std::size_t r = 0; r < region_.size(); ++r) {
    const auto i = static_cast<std::size_t>(region_[r]);
    for (std::size_t a = 0; a < 3; ++a) {
      const std::size_t k = 3 * i + a;
      const double value = free_dof(k) ? force_[k] + load_factor * fext[k] : 0.0;
      residual_[3 * r + a] = value;
      sum += value * value;
    }
  }
  return std::sqrt(sum);
}

int LocalRelaxation::solve_region(const std::vector<double>& u, double forcing,
                                  int max_iterations) {
  const auto& v = equilibrium_.view();
  const auto& inverse_mass = equilibrium_.inverse_masses();
  const std::size_t m = 3 * region_.size();
  double rz = 0, start_norm = 0;
  for (std::size_t c = 0; c < m; ++c) {
    const std::size_t k = global_dof(c);
    step_[c] = 0;
    cg_residual_[c] = residual_[c];
    preconditioned_[c] = free_dof(k) ? inverse_mass[k] * residual_[c] : 0.0;
    p_[k] = preconditioned_[c];
    rz += cg_residual_[c] * preconditioned_[c];
    start_norm += residual_[c] * residual_[c];
  }
  start_norm = std::sqrt(start_norm);
  int iterations = 0;
  for (int it = 0; it < max_iterations; ++it) {
    forces::apply_tangent_on(v, with_ring_, region_, u.data(), equilibrium_.shell_sums().data(),
                             p_.data(), direction_sums_.data(), q_.data(),
                             forces::GeometricTerm::tension_only);
    ++iterations;
    double pq = 0;
    for (std::size_t c = 0; c < m; ++c) {
      const std::size_t k = global_dof(c);
      if (free_dof(k)) pq += p_[k] * q_[k];
    }
    // A direction of no stiffness (a loose piece inside the region): keep the step so far.
    if (!(pq > 0)) break;
    const double alpha = rz / pq;
    double norm = 0;
    for (std::size_t c = 0; c < m; ++c) {
      const std::size_t k = global_dof(c);
      if (!free_dof(k)) continue;
      step_[c] += alpha * p_[k];
      cg_residual_[c] -= alpha * q_[k];
      norm += cg_residual_[c] * cg_residual_[c];
    }
    if (std::sqrt(norm) <= forcing * start_norm) break;
    double rz_next = 0;
    for (std::size_t c = 0; c < m; ++c) {
      const std::size_t k = global_dof(c);
      preconditioned_[c] = free_dof(k) ? inverse_mass[k] * cg_residual_[c] : 0.0;
      rz_next += cg_residual_[c] * preconditioned_[c];
    }
    const double beta = rz_next / rz;
    rz = rz_next;
    for (std::size_t c = 0; c < m; ++c) {
      const std::size_t k = global_dof(c);
      p_[k] = preconditioned_[c] + beta * p_[k];
    }
  }
  // p is zero outside the region's free DOFs for the next solve.
  for (std::size_t c = 0; c < m; ++c) p_[global_dof(c)] = 0.0;
  return iterations;
}

void LocalRelaxation::newton_region(std::vector<double>& u, double load_factor, double target,
                                    const LocalSettings& local, LocalStats& stats) {
  const double n = static_cast<double>(equilibrium_.num_particles());
  const double pass = static_cast<double>(with_ring_.size()) / n;  // one region pass, in lattices
  double norm = evaluate_region(u, load_factor);
  stats.work += pass;
  target = std::max(target, local.reduction * norm);
  const std::size_t m = 3 * region_.size();
  for (int step = 0; step < local.max_newton_steps && norm > target; ++step) {
    const int cg = solve_region(u, kForcing, local.max_cg_iterations);
    stats.cg_iterations += cg;
    stats.work += 2.0 * pass * cg;  // a tangent product costs about two force passes
    for (std::size_t c = 0; c < m; ++c) start_[c] = u[global_dof(c)];
    // Backtracking on the region's residual norm.
    bool accepted = false;
    double t = 1.0, trial = norm;
    for (int halving = 0; halving <= kLineSearchHalvings; ++halving, t *= 0.5) {
      for (std::size_t c = 0; c < m; ++c) u[global_dof(c)] = start_[c] + t * step_[c];
      trial = evaluate_region(u, load_factor);
      stats.work += pass;
      if (trial < norm) {
        accepted = true;
        break;
      }
    }
    ++stats.newton_steps;
    if (!accepted) {
      for (std::size_t c = 0; c < m; ++c) u[global_dof(c)] = start_[c];
      evaluate_region(u, load_factor);  // the shell sums of the kept state
      stats.work += pass;
      break;
    }
    norm = trial;
  }
}

LocalStats LocalRelaxation::relax(std::vector<double>& u, double load_factor,
                                  std::span<const std::size_t> seeds,
                                  const RelaxationSettings& settings, const LocalSettings& local) {
  const bool trace = std::getenv("LPM_DEBUG_LOCAL") != nullptr;
  LocalStats stats;
  equilibrium_.begin_relaxation(u, load_factor, settings);
  equilibrium_.evaluate(u, load_factor);
  ++stats.global_evaluations;
  auto [residual, reference] = equilibrium_.residual_norms(load_factor);
  stats.start_residual = stats.residual = residual;
  stats.reference = reference;
  if (residual <= settings.tolerance * reference) {
    stats.converged = true;
    return stats;
  }
  const double max_particles =
      local.max_fraction * static_cast<double>(equilibrium_.num_particles());
  int hops = std::max(1, local.hops);
  for (int growth = 0; growth <= local.growths; ++growth, hops *= 2) {
    build_region(seeds, hops);
    if (region_.empty() || static_cast<double>(region_.size()) > max_particles) break;
    ++stats.regions;
    stats.region_particles = region_.size();
    newton_region(u, load_factor, kRegionTarget * settings.tolerance * reference, local, stats);
    equilibrium_.evaluate(u, load_factor);
    ++stats.global_evaluations;
    std::tie(residual, reference) = equilibrium_.residual_norms(load_factor);
    if (trace)  // docs/solvers.md, "Local re-equilibration": the residual left vs the region
      std::fprintf(stderr, "[local region] hops %d particles %zu ring %zu residual %.3e\n", hops,
                   region_.size(), with_ring_.size() - region_.size(), residual / reference);
    stats.residual = residual;
    stats.reference = reference;
    if (residual <= settings.tolerance * reference) {
      stats.converged = true;
      break;
    }
  }
  return stats;
}

}  // namespace lpm::solver
