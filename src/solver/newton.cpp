// The Newton methods: Newton's method on the exact matrix-free tangent, each linear system solved
// by conjugate gradients, preconditioned with the Gerschgorin diagonal (newton_pcg) or with a
// sparse Cholesky factor of the assembled stiffness (newton_factor)
// (docs/solvers.md). The factored matrix is the material stiffness at the reference geometry while
// the lattice is intact, and the tangent of the state at the last refresh (geometric term of
// tensile bonds only) once bonds have broken, with a small diagonal shift and identity rows for
// prescribed and frozen DOFs. Kept across load steps and refreshed when CG needs many iterations
// (a checkpoint stores what it was built from, so a restarted run factors what an uninterrupted
// one did: solver/preconditioner_basis.hpp; distributed runs refresh at every step start). After a
// bond breaks, the true stiffness differs from the factored one by a low-rank term; CG absorbs it
// in a few extra iterations, so one factor serves many rows.
#include "lpm/solver/newton.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <tuple>

#include "lpm/core/error.hpp"

namespace lpm::solver {

NewtonSolver::NewtonSolver(config::SolverMethod method, const forces::LatticeView& view,
                           const loading::Boundary& boundary,
                           std::unique_ptr<Preconditioner> preconditioner)
    : method_(method),
      equilibrium_(view, boundary),
      preconditioner_(std::move(preconditioner)),
      fallback_(equilibrium_) {}

void NewtonSolver::allocate_work() {
  const std::size_t n = equilibrium_.num_particles();
  if (!cg_direction_.empty() || n == 0) return;
  // A distributed run: the CG direction has ghost values (the tangent product reads them two hops
  // out), and the directional shell sums cover the inner ghosts (forces::apply_tangent).
  cg_direction_.assign(3 * equilibrium_.num_stored(), 0.0);
  cg_product_.assign(3 * n, 0.0);
  cg_step_.assign(3 * n, 0.0);
  direction_sums_.assign(forces::kShellSumStride * forces::shell_sum_count(equilibrium_.view()),
                         0.0);
  cg_preconditioned_.assign(3 * n, 0.0);
  start_displacement_.assign(3 * n, 0.0);
  best_displacement_.assign(3 * n, 0.0);
  step_start_residual_.assign(3 * n, 0.0);
}

RelaxationStats NewtonSolver::relax(std::vector<double>& u, double load_factor,
                                    const RelaxationSettings& settings,
                                    const ProgressCallback& progress) {
  equilibrium_.begin_relaxation(u, load_factor, settings);
  equilibrium_.exchange_ghosts(u);  // the prescribed DOFs and the last state of the ghosts
  allocate_work();
  RelaxationStats stats;
  if (relax_newton(u, load_factor, settings, progress, stats)) return stats;
  // Negative curvature or a stalled Newton iteration: continue from where Newton got to with ADR
  // (always stable, needs no definiteness), with the rest of the iteration budget.
  auto adr = fallback_.relax(u, load_factor, settings, progress, stats.iterations);
  adr.newton_steps = stats.newton_steps;
  adr.newton_stalled = stats.newton_stalled;
  adr.fell_back_to_adr = true;
  adr.factorizations = stats.factorizations;
  adr.factor_unavailable = stats.factor_unavailable;
  return adr;
}

bool NewtonSolver::relax_newton(std::vector<double>& u, double load_factor,
                                const RelaxationSettings& settings,
                                const ProgressCallback& progress, RelaxationStats& stats) {
  const bool trace = std::getenv("LPM_DEBUG_NEWTON") != nullptr;  // docs/solvers.md, diagnostics
  if (!preconditioner_->prepare(equilibrium_, u, settings, stats, on_message)) {
    stats.factor_unavailable = true;
    return false;
  }
  const auto m = static_cast<std::ptrdiff_t>(3 * equilibrium_.num_particles());
  auto& r = equilibrium_.residual();  // r = f + λ f_ext on free DOFs; CG's linear residual
  auto& dots = equilibrium_.dots();
  auto& p = cg_direction_;
  auto& q = cg_product_;
  auto& x = cg_step_;
  auto& z = cg_preconditioned_;
  auto free = [&](std::size_t k) { return equilibrium_.is_free(k); };
  // z = P⁻¹ r on free DOFs: the factor's solve (newton_factor) or the Gerschgorin masses as a
  // Jacobi-like diagonal (newton_pcg), solver/preconditioner.hpp. The only difference of the
  // methods.
  // With the trace on, the seconds of each step's CG and of its preconditioner applications
  // (docs/solvers.md, diagnostics; bench/mpi_newton_amg.py reads them).
  using Clock = std::chrono::steady_clock;
  double precondition_seconds = 0;
  auto precondition = [&] {
    if (!trace) return preconditioner_->apply(equilibrium_, r, z);
    const auto t0 = Clock::now();
    preconditioner_->apply(equilibrium_, r, z);
    precondition_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  };
  // A Newton iteration that gives up hands over to ADR from where it started: its steps along
  // the near-null directions of mechanisms can leave displacements ADR would take long to undo.
  // If Newton got close before it stalled (the residual 100× below the start's), ADR goes on from
  // the best iterate instead: near the solution Newton stalls on the last digits, not on a
  // mechanism.
  start_displacement_ = u;
  double start_residual = -1, best_residual = std::numeric_limits<double>::infinity();
  auto give_up = [&] {
    u = best_residual <= 1e-2 * start_residual ? best_displacement_ : start_displacement_;
    return false;
  };
  double previous_residual = std::numeric_limits<double>::infinity();
  int slow_steps = 0;
  double step_slope = 0;  // r₀·x of the last Newton step (line search)
  // Newton on the exact tangent first. When it stalls or meets negative curvature (compressed
  // chains beside cracks buckle: their geometric term is negative), it goes on once more from its
  // best iterate as a modified Newton method whose matrix drops the geometric term of compressed
  // bonds: positive semi-definite, so CG does not truncate, and the iteration still converges
  // (linearly, at a rate set by how small that term is next to the material stiffness).
  auto geometric = forces::GeometricTerm::exact;
  int steps_at_switch = 0;
  auto switch_to_modified = [&](int newton) {
    if (geometric != forces::GeometricTerm::exact) return false;
    geometric = forces::GeometricTerm::tension_only;
    if (best_residual < start_residual) u = best_displacement_;
    previous_residual = std::numeric_limits<double>::infinity();
    slow_steps = 0;
    steps_at_switch = newton;
    return true;
  };
  // A distributed run (docs/distributed.md, "Newton-AMG"): every evaluation reads the ghosts'
  // current displacements, every tangent product the ghosts' p; every dot product and norm is a
  // global fixed-order sum (dots, Equilibrium::set_collective), so every process takes the same
  // branch at every test below.
  for (int newton = 0;; ++newton) {
    equilibrium_.exchange_ghosts(u);
    equilibrium_.evaluate(u, load_factor);
    ++stats.iterations;
    auto [residual, reference] = equilibrium_.residual_norms(load_factor);
    // Line search on the energy: the forces are −∇Π, so along the step x the slope of Π is
    // −r(u₀ + t·x)·x, positive-going from −r₀·x < 0. A full step whose residual grew is kept if Π
    // still falls at its end (ill-conditioned mechanisms after cracks raise ‖r‖ on the way to the
    // minimum); if the slope has turned, the minimum along x is bracketed and found by regula falsi
    // (at most four more evaluations).
    if (newton > steps_at_switch && std::isfinite(previous_residual) &&
        !(residual < previous_residual)) {
      auto slope = [&] {
        return dots([&](std::size_t i, std::array<double, 3>& acc) {
          for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) acc[0] += r[k] * x[k];
        })[0];
      };
      double lo = 0, slope_lo = step_slope, hi = 1, slope_hi = slope(), t = 1;
      for (int search = 0;
           search < 4 && slope_hi < 0 && slope_lo > 0 && !(residual < previous_residual) &&
           stats.iterations < settings.max_iterations;
           ++search) {
        const double width = hi - lo;
        const double next = std::clamp(lo + width * slope_lo / (slope_lo - slope_hi),
                                       lo + 0.1 * width, hi - 0.1 * width);
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
        for (std::ptrdiff_t k = 0; k < m; ++k) u[k] += (next - t) * x[k];
        t = next;
        equilibrium_.exchange_ghosts(u);
        equilibrium_.evaluate(u, load_factor);
        ++stats.iterations;
        std::tie(residual, reference) = equilibrium_.residual_norms(load_factor);
        const double here = slope();
        if (here < 0) {
          hi = t;
          slope_hi = here;
        } else {
          lo = t;
          slope_lo = here;
        }
      }
    }
    stats.residual = residual;
    stats.reference = reference;
    stats.newton_steps = newton;
    if (newton == 0) start_residual = residual;
    if (residual < best_residual) {
      best_residual = residual;
      if (newton > 0) best_displacement_ = u;
    }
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
    if (equilibrium_.take_early_exit(settings, residual, reference)) {
      stats.converged = stats.early_exit = true;
      return true;
    }
    if (stats.iterations >= settings.max_iterations) return true;  // reported as not converged
    slow_steps = residual > 0.5 * previous_residual ? slow_steps + 1 : 0;
    previous_residual = residual;
    if (newton - steps_at_switch >= settings.max_newton_steps ||
        slow_steps >= settings.max_slow_newton_steps) {
      if (switch_to_modified(newton)) continue;
      stats.newton_stalled = true;
      return give_up();
    }
    if (!preconditioner_->prepare(equilibrium_, u, settings, stats, on_message)) {
      stats.factor_unavailable = true;
      return give_up();
    }
    // Each linear solve goes to half the final tolerance, as newton-pcg always did. (An inexact
    // Newton forcing term of 1e-3 × the residual was measured on bench/scenes/slender_coupon.json
    // at 24 instead of 31 iterations: a possible gain, not adopted yet.)
    const double target = 0.5 * settings.tolerance * reference;
    const auto cg_start = trace ? Clock::now() : Clock::time_point{};
    precondition_seconds = 0;
    step_start_residual_ = r;  // CG turns r into the linear residual
    precondition();
    const auto init = dots([&](std::size_t i, std::array<double, 3>& acc) {
      for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
        x[k] = 0;
        p[k] = z[k];
        acc[0] += r[k] * z[k];
      }
    });
    double rz = init[0];
    int cg = 0;
    bool restart = false;
    for (;;) {
      equilibrium_.exchange_ghosts(p);
      forces::apply_tangent(equilibrium_.view(), u.data(), equilibrium_.shell_sums().data(),
                            p.data(), direction_sums_.data(), q.data(), geometric);
      ++stats.iterations;
      ++cg;
      const double pq = dots([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k)
          if (free(k)) acc[0] += p[k] * q[k];
      })[0];
      // Negative curvature along p (compressed bonds of mechanisms left by cracks, whose
      // geometric stiffness is negative): keep the part of the step found so far (truncated CG,
      // a descent direction) and let Newton go on. A curvature at round-off level (a singular
      // direction, or CG at the floor of a vanishing residual), or one at the first CG step:
      // Newton gives up and ADR, which needs no definiteness, finishes.
      if (!(pq > 1e-14 * rz)) {
        if (cg == 1 || !(pq < -1e-14 * rz)) {
          if (!switch_to_modified(newton)) return give_up();
          restart = true;
        }
        break;
      }
      const double alpha = rz / pq;
      const auto upd = dots([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
          if (!free(k)) continue;
          x[k] += alpha * p[k];
          r[k] -= alpha * q[k];
          acc[0] += r[k] * r[k];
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
      const double rz_new = dots([&](std::size_t i, std::array<double, 3>& acc) {
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) acc[0] += r[k] * z[k];
      })[0];
      const double beta = rz_new / rz;
      rz = rz_new;
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
      for (std::ptrdiff_t k = 0; k < m; ++k) p[k] = z[k] + beta * p[k];
    }
    if (trace)
      std::fprintf(stderr, "[newton %d] cg %d in %.4f s, preconditioner %.4f s\n", newton, cg,
                   std::chrono::duration<double>(Clock::now() - cg_start).count(),
                   precondition_seconds);
    if (restart) continue;
    // Many CG iterations with a factor of an earlier state (bonds broken since, or a damaged
    // lattice that has moved): refactor before the next step.
    preconditioner_->linear_solve_done(equilibrium_, cg, settings);
    // r₀·x: the energy's slope along the step at its start (with the sign reversed).
    step_slope = dots([&](std::size_t i, std::array<double, 3>& acc) {
      for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) acc[0] += step_start_residual_[k] * x[k];
    })[0];
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
    for (std::ptrdiff_t k = 0; k < m; ++k) u[k] += x[k];
  }
}

}  // namespace lpm::solver
