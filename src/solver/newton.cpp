// The Newton methods: Newton's method on the exact matrix-free tangent, each linear system solved
// by conjugate gradients, preconditioned with the Gerschgorin diagonal (newton_pcg) or with a
// sparse Cholesky factor of the assembled stiffness (newton_factor)
// (docs/solvers.md). The factored matrix is the material stiffness at the reference geometry while
// the lattice is intact, and the tangent of the state at the last refresh (geometric term of
// tensile bonds only) once bonds have broken, with a small diagonal shift and identity rows for
// prescribed and frozen DOFs. Refreshed at the start of every load step of a damaged lattice (so a
// restarted run factors what an uninterrupted one does) and when CG needs many iterations. After a
// bond breaks, the true stiffness differs from the factored one by a low-rank term; CG absorbs it
// in a few extra iterations, so one factor serves many rows.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <tuple>

#include "lpm/core/error.hpp"
#include "lpm/core/memory.hpp"
#include "lpm/solver/relaxation.hpp"

namespace lpm::solver {

namespace {
std::string bytes_text(double bytes) {
  std::ostringstream s;
  s.precision(3);
  if (bytes >= 1e9)
    s << bytes / 1e9 << " GB";
  else
    s << bytes / 1e6 << " MB";
  return s.str();
}
}  // namespace

bool DynamicRelaxation::build_factor(const std::vector<double>& u,
                                     const RelaxationSettings& settings, RelaxationStats& stats) {
  if (factor_refused_) return false;
  const auto note = [&](const std::string& text) {
    if (on_message) on_message(text);
  };
  if (!sparse_factor_available()) {
    factor_refused_ = true;
    note("solver: this build has no sparse factor (LPM_WITH_CHOLMOD=OFF); using adr");
    return false;
  }
  if (!factor_) {
    factor_ = std::make_unique<SparseCholesky>();
    factor_matrix_ = stiffness_pattern(view_, settings.factor.stencil);
    const auto est = factor_->analyze(factor_matrix_);
    double limit = settings.factor.memory_limit_bytes;
    if (limit <= 0) {
      const double available = static_cast<double>(core::available_memory_bytes());
      limit = available > 0 ? 0.5 * available : std::numeric_limits<double>::infinity();
    }
    std::ostringstream msg;
    msg << "solver: sparse factor of " << est.dofs << " DOFs ("
        << (settings.factor.stencil == Stencil::local ? "local" : "tangent") << " stencil, "
        << est.ordering << " ordering): " << bytes_text(est.factor_bytes) << ", " << est.flops / 1e9
        << " GFlop per factorisation";
    if (est.factor_bytes > limit) {
      msg << " exceeds the limit of " << bytes_text(limit) << "; using adr instead";
      factor_refused_ = true;
      factor_.reset();
      factor_matrix_ = BlockSparseMatrix{};
      note(msg.str());
      return false;
    }
    note(msg.str());
    constrained_.assign(3 * n_, 0);
  }
  const auto& kind = boundary_.dof_kind;
  for (std::size_t k = 0; k < 3 * n_; ++k)
    constrained_[k] = !(kind[k] == loading::kFree && inverse_mass_[k] > 0);
  // Intact lattice: the material stiffness at the reference geometry (it depends on nothing that
  // changes, so one factor serves every elastic step). Once bonds have broken: the tangent of the
  // current state with the geometric term of tensile bonds — after cracking, the tension of intact
  // fibres is what holds cracked plies together (no material stiffness across a crack, a string's
  // F/l), and without it CG needs hundreds of iterations (docs/solvers.md).
  bool damaged = false;
  for (std::size_t b = 0; b < view_.row_begin[n_] && !damaged; ++b)
    damaged = view_.state[b] != bonds::kIntact;
  damaged_ = damaged;
  if (damaged) {
    forces::compute_shell_sums(view_, u.data(), shell_sums_.data());
    assemble_stiffness(view_, u.data(), shell_sums_.data(), constrained_.data(), factor_matrix_,
                       GeometricTerm::tension_only);
  } else {
    assemble_stiffness(view_, nullptr, nullptr, constrained_.data(), factor_matrix_);
  }
  // A small shift keeps the factor defined when broken bonds leave mechanisms that the fragment
  // search does not freeze (e.g. fibre chains of a cracked 90° ply held by normal bonds only:
  // sliding is resisted only at second order). It depends on the constants only (reproducible).
  const double shift = settings.factor.shift * max_spring_constant_;
  for (std::size_t i = 0; i < n_; ++i) {
    double* block = &factor_matrix_.value[9 * static_cast<std::size_t>(factor_matrix_.find(
                                                  i, static_cast<std::int32_t>(i)))];
    for (int r = 0; r < 3; ++r)
      if (!constrained_[3 * i + r]) block[4 * r] += shift;
  }
  const bool ok = factor_->factorize(factor_matrix_);
  ++stats.factorizations;
  if (factor_->factorizations() == 1) {
    std::ostringstream msg;
    msg.precision(3);
    msg << "solver: first factorisation " << factor_->last_factor_seconds() << " s";
    note(msg.str());
  }
  factor_stale_ = false;
  bonds_changed_since_factor_ = false;
  if (!ok) {
    // Not positive definite: a mechanism the fragment search does not catch (a chain of particles
    // hanging by single bonds) or a scene without enough supports. Jacobi-free ADR copes with both.
    note(
        "solver: the stiffness is not positive definite (an unsupported mechanism?); adr takes "
        "over for this step");
    factor_stale_ = true;
  }
  return ok;
}

bool DynamicRelaxation::relax_newton(std::vector<double>& u, double load_factor,
                                     const RelaxationSettings& settings,
                                     const ProgressCallback& progress, RelaxationStats& stats) {
  const bool use_factor = settings.method == Method::newton_factor;
  const bool trace = std::getenv("LPM_DEBUG_NEWTON") != nullptr;  // docs/solvers.md, diagnostics
  if (use_factor && (factor_stale_ || !factor_ || !factor_->factorized()) &&
      !build_factor(u, settings, stats)) {
    stats.factor_unavailable = true;
    return false;
  }
  const auto& kind = boundary_.dof_kind;
  const auto m = static_cast<std::ptrdiff_t>(3 * n_);
  auto& p = cg_direction_;
  auto& q = cg_product_;
  auto& x = cg_step_;
  auto& z = cg_preconditioned_;
  const auto& inverse_mass = inverse_mass_;
  auto free = [&](std::size_t k) { return kind[k] == loading::kFree && inverse_mass[k] > 0; };
  // z = P⁻¹ r on free DOFs: the factor's solve (r is zero elsewhere, and so is z), or the
  // Gerschgorin masses as a Jacobi-like diagonal (newton_pcg). The only difference of the methods.
  auto precondition = [&] {
    if (use_factor) {
      factor_->solve(residual_.data(), z.data());
      for (std::ptrdiff_t k = 0; k < m; ++k)
        if (!free(static_cast<std::size_t>(k))) z[k] = 0.0;
      return;
    }
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
    for (std::ptrdiff_t k = 0; k < m; ++k)
      z[k] = free(static_cast<std::size_t>(k)) ? residual_[k] * inverse_mass[k] : 0.0;
  };
  // A Newton iteration that gives up hands over to ADR from where it started: its steps along
  // the near-null directions of mechanisms can leave displacements ADR would take long to undo.
  start_displacement_ = u;
  auto give_up = [&] {
    u = start_displacement_;
    return false;
  };
  double previous_residual = std::numeric_limits<double>::infinity();
  int slow_steps = 0;
  double step_fraction = 1;  // of the last Newton step x still applied (backtracking)
  for (int newton = 0;; ++newton) {
    evaluate(u, load_factor);
    ++stats.iterations;
    auto [residual, reference] = residual_norms(load_factor);
    // Backtracking on ‖r‖: after cracks, a full Newton step can overshoot (rotating fragments,
    // mechanisms); halve it up to four times while the residual grew.
    while (newton > 0 && !(residual < previous_residual) && step_fraction > 1.0 / 16 &&
           std::isfinite(previous_residual)) {
      step_fraction *= 0.5;
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
      for (std::ptrdiff_t k = 0; k < m; ++k) u[k] -= step_fraction * x[k];
      evaluate(u, load_factor);
      ++stats.iterations;
      std::tie(residual, reference) = residual_norms(load_factor);
    }
    stats.residual = residual;
    stats.reference = reference;
    stats.newton_steps = newton;
    if (trace)
      std::fprintf(stderr, "[newton %d] residual %.3e ref %.3e its %lld\n", newton, residual,
                   reference, static_cast<long long>(stats.iterations));
    if (!std::isfinite(residual) || !std::isfinite(reference))
      throw RunError("relaxation diverged: non-finite forces after " +
                     std::to_string(stats.iterations - 1) +
                     " iterations (at the start of a Newton step)");
    if (residual <= settings.tolerance * reference) {
      stats.converged = true;
      return true;
    }
    if (take_early_exit(settings, residual, reference)) {
      stats.converged = stats.early_exit = true;
      return true;
    }
    if (stats.iterations >= settings.max_iterations) return true;  // reported as not converged
    slow_steps = residual > 0.5 * previous_residual ? slow_steps + 1 : 0;
    previous_residual = residual;
    if (newton >= settings.max_newton_steps || slow_steps >= 2) {
      stats.newton_stalled = true;
      return give_up();
    }
    if (use_factor && factor_stale_ && !build_factor(u, settings, stats)) {
      stats.factor_unavailable = true;
      return give_up();
    }
    // Each linear solve goes to half the final tolerance, as newton-pcg always did. (An inexact
    // Newton forcing term of 1e-3 × the residual was measured on bench/scenes/slender_coupon.json
    // at 24 instead of 31 iterations: a possible gain, not adopted yet.)
    const double target = 0.5 * settings.tolerance * reference;
    precondition();
    const auto init = dots_([&](std::size_t i, std::array<double, 3>& acc) {
      for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
        x[k] = 0;
        p[k] = z[k];
        acc[0] += residual_[k] * z[k];
      }
    });
    double rz = init[0];
    int cg = 0;
    for (;;) {
      forces::apply_tangent(view_, u.data(), shell_sums_.data(), p.data(), direction_sums_.data(),
                            q.data());
      ++stats.iterations;
      ++cg;
      const double pq = dots_([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k)
          if (free(k)) acc[0] += p[k] * q[k];
      })[0];
      // Negative curvature along p (compressed bonds of mechanisms left by cracks, whose
      // geometric stiffness is negative): keep the part of the step found so far (truncated CG,
      // a descent direction) and let Newton go on. A curvature at round-off level (a singular
      // direction, or CG at the floor of a vanishing residual), or one at the first CG step:
      // Newton gives up and ADR, which needs no definiteness, finishes.
      if (!(pq > 1e-14 * rz)) {
        if (cg == 1 || !(pq < -1e-14 * rz)) return give_up();
        break;
      }
      const double alpha = rz / pq;
      const auto upd = dots_([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
          if (!free(k)) continue;
          x[k] += alpha * p[k];
          residual_[k] -= alpha * q[k];
          acc[0] += residual_[k] * residual_[k];
        }
      });
      const double linear_residual = std::sqrt(upd[0]);
      if (progress && settings.progress_every > 0 &&
          stats.iterations % settings.progress_every == 0)
        progress(stats.iterations, linear_residual / reference);
      if (linear_residual <= target || stats.iterations >= settings.max_iterations) break;
      if (settings.stop && settings.stop->load(std::memory_order_relaxed) != 0) {
        stats.interrupted = true;
        return true;
      }
      precondition();
      const double rz_new = dots_([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) acc[0] += residual_[k] * z[k];
      })[0];
      const double beta = rz_new / rz;
      rz = rz_new;
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
      for (std::ptrdiff_t k = 0; k < m; ++k) p[k] = z[k] + beta * p[k];
    }
    // Many CG iterations with a factor of an earlier state (bonds broken since, or a damaged
    // lattice that has moved): refactor before the next step.
    if (use_factor && cg > settings.factor.refresh_iterations &&
        (bonds_changed_since_factor_ || damaged_))
      factor_stale_ = true;
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
    for (std::ptrdiff_t k = 0; k < m; ++k) u[k] += x[k];
    step_fraction = 1;
  }
}

}  // namespace lpm::solver
