#include "lpm/solver/relaxation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "lpm/core/error.hpp"
#include "lpm/core/reduce.hpp"

namespace lpm::solver {

using bonds::kDirections;
using bonds::kIntact;
using bonds::kNumDirections;

namespace {
// Margin over the Gerschgorin bound: it ignores the geometric stiffness F/L (I − e⊗e).
constexpr double kMassSafety = 1.1;
}  // namespace

DynamicRelaxation::DynamicRelaxation(const forces::LatticeView& view, const loading::Boundary& boundary)
    : view_(view),
      boundary_(boundary),
      n_(view.num_particles),
      mass_(3 * n_),
      velocity_(3 * n_),
      force_(3 * n_),
      residual_(3 * n_),
      previous_residual_(3 * n_),
      shell_sums_(forces::kShellSumStride * n_),
      cg_direction_(3 * n_),
      cg_product_(3 * n_),
      cg_step_(3 * n_),
      direction_sums_(forces::kShellSumStride * n_),
      sums_(n_),
      dots_(n_) {
  double k_max = 0;
  for (double k : view.constants->k) k_max = std::max(k_max, std::abs(k));
  force_scale_ = 1e-14 * k_max * view.constants->rest_length[0];
  update_masses();
}

void DynamicRelaxation::update_masses() {
  // Gerschgorin bound of the stiffness row of DOF (i, α):
  //   Σ_b |e_bα| Σ_b' |∂F_b/∂ΔL_b'| · 2 Σ_β |e_b'β|
  // where b' runs over b itself and the other bonds of the same shell at both ends of b
  // (the nonlocal couplings; THEORY.md §5 gives ∂F_b/∂ΔL_b' = (T_b + T_b')/8 at a shared end).
  const auto& c = *view_.constants;
  double unit_abs_sum[kNumDirections];
  double unit_abs[kNumDirections][3];
  for (int d = 0; d < kNumDirections; ++d) {
    const double len = c.rest_length[kDirections[d].shell];
    unit_abs_sum[d] = 0;
    for (int a = 0; a < 3; ++a) {
      unit_abs[d][a] = std::abs(c.offset[d][a]) / len;
      unit_abs_sum[d] += unit_abs[d][a];
    }
  }
  const auto n = static_cast<std::ptrdiff_t>(n_);
  const auto& v = view_;
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    double row[3] = {0, 0, 0};
    const std::size_t pi = static_cast<std::size_t>(v.ply[i]) * kNumDirections;
    for (std::uint32_t b = v.row_begin[i]; b < v.row_begin[i + 1]; ++b) {
      if (v.state[b] != kIntact) continue;
      const int d = v.direction[b];
      const int s = kDirections[d].shell;
      const auto j = static_cast<std::size_t>(v.neighbour[b]);
      const std::size_t pj = static_cast<std::size_t>(v.ply[j]) * kNumDirections;
      double coupling = std::abs(0.25 * (c.k[pi + d] + c.k[pj + d]) + 0.25 * (c.T[pi + d] + c.T[pj + d])) *
                        2.0 * unit_abs_sum[d];
      if (c.nonlocal) {
        for (std::uint32_t m = v.row_begin[i]; m < v.row_begin[i + 1]; ++m) {
          const int dm = v.direction[m];
          if (m == b || v.state[m] != kIntact || kDirections[dm].shell != s) continue;
          coupling += std::abs(0.125 * (c.T[pi + d] + c.T[pi + dm])) * 2.0 * unit_abs_sum[dm];
        }
        for (std::uint32_t m = v.row_begin[j]; m < v.row_begin[j + 1]; ++m) {
          const int dm = v.direction[m];
          if (static_cast<std::size_t>(v.neighbour[m]) == i || v.state[m] != kIntact || kDirections[dm].shell != s)
            continue;
          coupling += std::abs(0.125 * (c.T[pj + d] + c.T[pj + dm])) * 2.0 * unit_abs_sum[dm];
        }
      }
      for (int a = 0; a < 3; ++a) row[a] += unit_abs[d][a] * coupling;
    }
    // One value for the three components: the bound must survive bonds rotating away from their
    // reference directions (fragments, large deformation), and a component with no stiffness in
    // the reference state must not get a zero mass.
    const double bound = (!frozen_.empty() && frozen_[i]) ? 0.0 : std::max({row[0], row[1], row[2]});
    for (int a = 0; a < 3; ++a) mass_[3 * i + a] = 0.25 * kMassSafety * bound;
  }
}

void DynamicRelaxation::set_frozen(std::vector<std::uint8_t> frozen) {
  frozen_ = std::move(frozen);
  update_masses();
}

void DynamicRelaxation::evaluate(const std::vector<double>& u, double load_factor) {
  forces::internal_forces(view_, u.data(), shell_sums_.data(), force_.data());
  ++force_evaluations_;
  const auto& kind = boundary_.dof_kind;
  const auto& fext = boundary_.applied_force;
  const auto m = static_cast<std::ptrdiff_t>(3 * n_);
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
  for (std::ptrdiff_t k = 0; k < m; ++k) {
    residual_[k] = (kind[k] == loading::kFree && mass_[k] > 0) ? force_[k] + load_factor * fext[k] : 0.0;
  }
}

void DynamicRelaxation::set_prescribed(std::vector<double>& u, double load_factor) const {
  const auto& kind = boundary_.dof_kind;
  const auto& target = boundary_.prescribed_displacement;
  const auto m = static_cast<std::ptrdiff_t>(3 * n_);
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
  for (std::ptrdiff_t k = 0; k < m; ++k)
    if (kind[k] == loading::kPrescribed) u[k] = load_factor * target[k];
}

RelaxationStats DynamicRelaxation::relax(std::vector<double>& u, double load_factor, const RelaxationSettings& settings,
                                         const ProgressCallback& progress) {
  set_prescribed(u, load_factor);
  reference_floor_ = settings.reference_floor;
  if (settings.method == Method::newton_pcg) {
    RelaxationStats stats;
    if (relax_newton_pcg(u, load_factor, settings, progress, stats)) return stats;
    // Negative curvature: continue from where Newton got to with ADR (always stable).
    auto adr = relax_adr(u, load_factor, settings, progress, stats.iterations);
    adr.newton_steps = stats.newton_steps;
    adr.fell_back_to_adr = true;
    return adr;
  }
  return relax_adr(u, load_factor, settings, progress, 0);
}

std::pair<double, double> DynamicRelaxation::residual_norms(double load_factor) {
  const auto& kind = boundary_.dof_kind;
  const auto& fext = boundary_.applied_force;
  const auto totals = dots_([&](std::size_t i, std::array<double, 3>& acc) {
    for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
      if (kind[k] == loading::kPrescribed) {
        acc[1] += force_[k] * force_[k];
      } else {
        const double fa = load_factor * fext[k];
        acc[0] += residual_[k] * residual_[k];
        acc[2] += fa * fa;
      }
    }
  });
  return {std::sqrt(totals[0]), std::max({std::sqrt(totals[1]), std::sqrt(totals[2]), force_scale_, reference_floor_})};
}

bool DynamicRelaxation::relax_newton_pcg(std::vector<double>& u, double load_factor, const RelaxationSettings& settings,
                                         const ProgressCallback& progress, RelaxationStats& stats) {
  const auto& kind = boundary_.dof_kind;
  const auto m = static_cast<std::ptrdiff_t>(3 * n_);
  auto& p = cg_direction_;
  auto& q = cg_product_;
  auto& x = cg_step_;
  auto free = [&](std::size_t k) { return kind[k] == loading::kFree && mass_[k] > 0; };
  for (int newton = 0;; ++newton) {
    evaluate(u, load_factor);
    ++stats.iterations;
    const auto [residual, reference] = residual_norms(load_factor);
    stats.residual = residual;
    stats.reference = reference;
    stats.newton_steps = newton;
    if (!std::isfinite(residual) || !std::isfinite(reference))  // reference: reactions (prescribed DOFs) too
      throw RunError("relaxation diverged: non-finite forces at the start of a Newton step");
    if (residual <= settings.tolerance * reference) {
      stats.converged = true;
      return true;
    }
    if (stats.iterations >= settings.max_iterations || newton >= 50) return true;  // reported as not converged
    // PCG for K·x = r with the Gerschgorin masses as the (Jacobi-like) preconditioner; r is kept in residual_.
    const double target = 0.5 * settings.tolerance * reference;
    auto init = dots_([&](std::size_t i, std::array<double, 3>& acc) {
      for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
        x[k] = 0;
        if (!free(k)) {
          p[k] = 0;
          continue;
        }
        p[k] = residual_[k] / mass_[k];
        acc[0] += residual_[k] * p[k];
      }
    });
    double rz = init[0];
    for (;;) {
      forces::apply_tangent(view_, u.data(), shell_sums_.data(), p.data(), direction_sums_.data(), q.data());
      ++stats.iterations;
      const double pq = dots_([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k)
          if (free(k)) acc[0] += p[k] * q[k];
      })[0];
      if (!(pq > 1e-14 * rz)) {
        // Not positive definite along p (or singular: a loose fragment): drop this Newton step and
        // let ADR, which needs no definiteness, finish from the last state.
        return false;
      }
      const double alpha = rz / pq;
      const auto upd = dots_([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
          if (!free(k)) continue;
          x[k] += alpha * p[k];
          residual_[k] -= alpha * q[k];
          acc[0] += residual_[k] * residual_[k] / mass_[k];
          acc[1] += residual_[k] * residual_[k];
        }
      });
      const double linear_residual = std::sqrt(upd[1]);
      if (progress && settings.progress_every > 0 && stats.iterations % settings.progress_every == 0)
        progress(stats.iterations, linear_residual / reference);
      if (linear_residual <= target || stats.iterations >= settings.max_iterations) break;
      if (settings.stop && settings.stop->load(std::memory_order_relaxed) != 0) {
        stats.interrupted = true;
        return true;
      }
      const double beta = upd[0] / rz;
      rz = upd[0];
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
      for (std::ptrdiff_t k = 0; k < m; ++k)
        if (free(static_cast<std::size_t>(k))) p[k] = residual_[k] / mass_[k] + beta * p[k];
    }
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
    for (std::ptrdiff_t k = 0; k < m; ++k) u[k] += x[k];
  }
}

RelaxationStats DynamicRelaxation::relax_adr(std::vector<double>& u, double load_factor,
                                             const RelaxationSettings& settings, const ProgressCallback& progress,
                                             std::int64_t iterations_so_far) {
  const auto& kind = boundary_.dof_kind;
  const auto& fext = boundary_.applied_force;
  const auto m = static_cast<std::ptrdiff_t>(3 * n_);
  std::fill(velocity_.begin(), velocity_.end(), 0.0);

  RelaxationStats stats;
  double initial_residual = -1;
  for (std::int64_t iter = iterations_so_far;; ++iter) {
    evaluate(u, load_factor);
    // One fixed-order reduction for everything this step needs:
    // [0] ‖r‖², [1] ‖reactions‖², [2] ‖applied‖², [3] uᵀ K̃ u, [4] uᵀu (Rayleigh quotient for damping).
    const bool first = iter == iterations_so_far;
    const auto totals = sums_([&](std::size_t i, std::array<double, 5>& acc) {
      for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
        if (kind[k] == loading::kPrescribed) {
          acc[1] += force_[k] * force_[k];
          continue;
        }
        const double fa = load_factor * fext[k];
        acc[0] += residual_[k] * residual_[k];
        acc[2] += fa * fa;
        if (!first && velocity_[k] != 0.0) {
          const double stiffness = -(residual_[k] - previous_residual_[k]) / (mass_[k] * velocity_[k]);
          acc[3] += u[k] * stiffness * u[k];
          acc[4] += u[k] * u[k];
        }
      }
    });
    const double residual = std::sqrt(totals[0]);
    const double reference = std::max({std::sqrt(totals[1]), std::sqrt(totals[2]), force_scale_, settings.reference_floor});
    stats.iterations = iter;
    stats.residual = residual;
    stats.reference = reference;
    // Non-finite forces may sit on prescribed DOFs only (a bond of zero length between two
    // prescribed particles): then the reactions, i.e. the reference, are what is not finite.
    if (!std::isfinite(residual) || !std::isfinite(reference)) {
      std::ostringstream msg;
      msg << "relaxation diverged: the residual became " << residual << " (reactions " << std::sqrt(totals[1])
          << ") after " << iter << " iterations (non-finite forces)";
      throw RunError(msg.str());
    }
    if (initial_residual < 0) initial_residual = std::max(residual, reference);
    if (residual > 1e10 * initial_residual) {
      std::ostringstream msg;
      msg << "relaxation diverged: the residual grew from " << initial_residual << " to " << residual << " in "
          << iter << " iterations";
      throw RunError(msg.str());
    }
    if (residual <= settings.tolerance * reference) {
      stats.converged = true;
      return stats;
    }
    if (iter >= settings.max_iterations) return stats;
    if (settings.stop && settings.stop->load(std::memory_order_relaxed) != 0) {
      stats.interrupted = true;
      return stats;
    }
    if (progress && settings.progress_every > 0 && iter % settings.progress_every == 0 && iter > 0)
      progress(iter, residual / reference);

    double damping = 0.0;
    if (!first && totals[4] > 0 && totals[3] > 0) damping = std::min(2.0 * std::sqrt(totals[3] / totals[4]), 1.99);
    const double a = first ? 0.0 : (2.0 - damping) / (2.0 + damping);
    const double b = first ? 0.5 : 2.0 / (2.0 + damping);
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
    for (std::ptrdiff_t k = 0; k < m; ++k) {
      if (kind[k] == loading::kPrescribed || mass_[k] <= 0) continue;
      velocity_[k] = a * velocity_[k] + b * residual_[k] / mass_[k];
      u[k] += velocity_[k];
      previous_residual_[k] = residual_[k];
    }
  }
}

}  // namespace lpm::solver
