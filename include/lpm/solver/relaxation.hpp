#pragma once
// Adaptive dynamic relaxation (Underwood; Kilic & Madenci 2010) with Gerschgorin fictitious
// masses that include the nonlocal couplings (docs/theory.md §8) and ONE global damping coefficient
// from a fixed-order reduction, so results do not depend on the thread count.
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lpm/core/reduce.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/loading/boundary.hpp"
#include "lpm/solver/sparse_factor.hpp"
#include "lpm/solver/stiffness.hpp"

namespace lpm::solver {

/// adr: adaptive dynamic relaxation only. newton_pcg: Newton steps whose linear systems are solved
/// by Jacobi-preconditioned conjugate gradients with the exact matrix-free tangent; falls back to
/// ADR if the tangent is not positive definite (e.g. after bonds break under compression).
/// newton_factor: the same Newton iteration with CG preconditioned by a sparse Cholesky factor of
/// the assembled stiffness at the current bond states (solver/newton.cpp), kept across rows
/// and increments and refreshed when bonds have broken and CG needs many iterations.
enum class Method { adr, newton_pcg, newton_factor };

/// Settings of the factor preconditioner (newton_factor).
struct FactorSettings {
  /// Which couplings the factored matrix holds (solver/stiffness.hpp): `local` (one hop, cheaper)
  /// or `tangent` (the full two-hop material stiffness).
  Stencil stencil = Stencil::local;
  /// A CG solve that needs more than this many iterations while bonds have broken since the factor
  /// was computed triggers a refactorisation before the next Newton step.
  int refresh_iterations = 40;
  /// Refuse to factor (and fall back to newton_pcg) when the factor would need more bytes.
  double memory_limit_bytes = 0;  // 0 = half of the available memory
  /// Diagonal shift of the factored matrix, relative to the largest spring constant.
  double shift = 1e-6;
};

struct RelaxationSettings {
  Method method = Method::adr;
  double tolerance = 1e-6;
  std::int64_t max_iterations = 200000;
  std::int64_t progress_every = 200;
  const std::atomic<int>* stop = nullptr;  // checked every iteration: return early when non-zero
  /// Lower bound of the force scale the residual is compared with: after the peak, reactions fall
  /// towards zero and a purely relative test would demand ever more digits of nothing.
  double reference_floor = 0;
  /// Newton-PCG: at most this many Newton steps; `max_slow_newton_steps` steps in a row that do not
  /// halve the residual also count as a stall. On a stall ADR finishes from Newton's starting
  /// state with the rest of the iteration budget (so "not converged" always means max_iterations
  /// were used).
  int max_newton_steps = 50;
  /// Near-mechanisms of a cracked and delaminated lattice (loose ligaments whose energy is
  /// quartic, not quadratic, in their motion) make Newton converge linearly, sometimes zig-zag,
  /// for several steps before it takes off. Each such step costs tens of CG iterations, while the
  /// ADR that a stall hands over to needs 10^3-10^4 sweeps there; a limit of 2 gave up on rows that
  /// 8 converges (docs/solvers.md, "Late rows").
  int max_slow_newton_steps = 8;
  FactorSettings factor;
  /// Shortcut for states that need not be converged to `tolerance`: the first time the relative
  /// residual is below `early_exit_tolerance`, `early_exit` is asked (with the internal forces of
  /// that state) whether to stop there; if it says yes, relax() returns with `early_exit` set. The
  /// run driver uses it after the last failure row, once the load has clearly fallen below the
  /// stop fraction: relaxing loose fragments to 1e-6 would change nothing the history reports.
  double early_exit_tolerance = 0;
  std::function<bool(const std::vector<double>& internal_force)> early_exit;
};

struct RelaxationStats {
  std::int64_t iterations = 0;
  double residual = 0;   // ‖r‖ on free DOFs at the end
  double reference = 0;  // max(‖applied force‖, ‖reactions‖)
  bool converged = false;
  bool interrupted = false;  // stopped by settings.stop
  std::int64_t newton_steps = 0;
  bool fell_back_to_adr = false;
  /// Newton-PCG only: Newton stopped making progress (the residual did not halve in a step, or
  /// the step cap was reached) and ADR finished from the state Newton started from.
  bool newton_stalled = false;
  /// newton_factor: numeric factorisations done during this relaxation, and whether the factor
  /// could not be used (too big, not positive definite, no CHOLMOD), so that ADR ran.
  std::int64_t factorizations = 0;
  bool factor_unavailable = false;
  bool early_exit = false;  // stopped by settings.early_exit (residual above the tolerance)
};

/// Called every `progress_every` iterations with (iteration, residual / reference).
using ProgressCallback = std::function<void(std::int64_t, double)>;

class DynamicRelaxation {
 public:
  DynamicRelaxation(const forces::LatticeView& view, const loading::Boundary& boundary);

  /// Recompute the fictitious masses from the current bond states (after bonds break).
  void update_masses();
  /// Particles to freeze (1 = detached fragment): zero mass, out of the residual. Empty = none.
  void set_frozen(std::vector<std::uint8_t> frozen);

  /// Relax `displacement` (3 per particle; free DOFs are the initial guess) to equilibrium at
  /// load factor λ. Prescribed DOFs are set to λ·target. Throws RunError on divergence.
  RelaxationStats relax(std::vector<double>& displacement, double load_factor,
                        const RelaxationSettings& settings, const ProgressCallback& progress = {});

  /// Internal forces, shell sums at the last evaluated state (the equilibrium after relax()).
  const std::vector<double>& internal_force() const { return force_; }
  const std::vector<double>& shell_sums() const { return shell_sums_; }
  /// Inverse fictitious masses, 3 per particle (0 = frozen): the only copy the solver keeps (the
  /// steps multiply by it). masses() recomputes the masses from it (tests, diagnostics).
  const std::vector<double>& inverse_masses() const { return inverse_mass_; }
  std::vector<double> masses() const;
  /// Total force evaluations so far.
  std::int64_t force_evaluations() const { return force_evaluations_; }

  /// newton_factor: refactor at the next solve if bonds broke since the last factor or the
  /// lattice is damaged (its factor depends on the state then). The run driver calls it at the
  /// start of every load step, so the factor in use at the start of any step is that of the step's
  /// starting state, as in a restarted run (bitwise restarts).
  void refresh_preconditioner() {
    if (bonds_changed_since_factor_ || damaged_) factor_stale_ = true;
  }
  /// The factor (estimate, timings) for reports; null before the first newton_factor solve.
  const SparseCholesky* factor() const { return factor_ ? factor_.get() : nullptr; }
  /// Receives one-line notes (factor size and time, fall-backs) for the user's log.
  std::function<void(const std::string&)> on_message;

 private:
  void evaluate(const std::vector<double>& u, double load_factor);  // forces + residual
  /// ADR: forces with the residual and this step's fixed-order reduction fused into the force pass.
  std::array<double, 5> evaluate_adr(const std::vector<double>& u, double load_factor, bool first);
  void allocate_newton_work();
  void set_prescribed(std::vector<double>& u, double load_factor) const;
  RelaxationStats relax_adr(std::vector<double>& u, double load_factor,
                            const RelaxationSettings& settings, const ProgressCallback& progress,
                            std::int64_t iterations_so_far);
  /// newton_pcg and newton_factor (solver/newton.cpp): false if Newton gave up (a stall, no
  /// usable factor, negative curvature at once); `stats` then holds the work done and `u` is back
  /// at its starting state for ADR.
  bool relax_newton(std::vector<double>& u, double load_factor, const RelaxationSettings& settings,
                    const ProgressCallback& progress, RelaxationStats& stats);
  /// Assemble and factor the stiffness at the current bond states. False if it cannot be used.
  bool build_factor(const std::vector<double>& u, const RelaxationSettings& settings,
                    RelaxationStats& stats);
  /// settings.early_exit, asked at most once per relax() (early_exit_asked_).
  bool take_early_exit(const RelaxationSettings& settings, double residual, double reference);
  bool early_exit_asked_ = false;
  /// ‖r‖ on free DOFs and max(‖reactions‖, ‖applied‖, floor) for the current evaluation.
  std::pair<double, double> residual_norms(double load_factor);

  forces::LatticeView view_;
  const loading::Boundary& boundary_;
  std::size_t n_;
  // ADR state. residual_ holds r of the last evaluation; ADR's fused pass reads the previous r from
  // it (damping estimate) before overwriting it, so no separate previous-residual array is needed.
  std::vector<double> inverse_mass_, velocity_, force_, residual_, shell_sums_;
  // Newton–PCG work arrays, allocated on first use (ADR runs never pay their 104 B per particle).
  std::vector<double> cg_direction_, cg_product_, cg_step_, direction_sums_;
  std::vector<std::array<double, 5>> block_sums_;  // per-block partial sums of ADR's fused pass
  core::FixedOrderSum<3> dots_;
  std::int64_t force_evaluations_ = 0;
  double max_spring_constant_ = 0;  // max |k| over plies and directions
  double force_scale_ = 0;
  double reference_floor_ = 0;
  std::vector<std::uint8_t> frozen_;  // absolute residual floor (a force from a strain of ~1e-14)
  // newton_factor: matrix, factor and its state; allocated on first use.
  std::unique_ptr<SparseCholesky> factor_;
  BlockSparseMatrix factor_matrix_;
  std::vector<std::uint8_t> constrained_;
  std::vector<double> cg_preconditioned_, start_displacement_, best_displacement_,
      step_start_residual_;
  bool factor_stale_ = true, bonds_changed_since_factor_ = true, factor_refused_ = false;
  bool damaged_ = false;  // some bond was broken at the last factorisation
};

}  // namespace lpm::solver
