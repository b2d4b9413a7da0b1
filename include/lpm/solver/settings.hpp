#pragma once
// What every solver method takes and reports (solver/solver.hpp): the settings of one relaxation,
// its statistics, and the progress and message callbacks.
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lpm/solver/stiffness.hpp"

namespace lpm::solver {

/// Settings of the factor preconditioner (newton_factor, solver/factor_preconditioner.hpp).
struct FactorSettings {
  /// Which couplings the factored matrix holds (solver/stiffness.hpp): `local` (one hop, cheaper)
  /// or `tangent` (the full two-hop material stiffness).
  Stencil stencil = Stencil::local;
  /// A CG solve that needs more than this many iterations while bonds have broken since the factor
  /// was computed triggers a refactorisation before the next Newton step.
  int refresh_iterations = 40;
  /// ... or when the CG solves since the factorisation needed more than this many iterations in
  /// all beyond the first solve's count: a factor kept across load steps goes out of date slowly
  /// (measured on the open-hole family, docs/solvers.md "When the factor is refreshed": a
  /// refactorisation costs about as much as 400-700 CG iterations with the factor there).
  std::int64_t refresh_excess_iterations = 400;
  /// Refuse to factor (and fall back to newton_pcg) when the factor would need more bytes.
  double memory_limit_bytes = 0;  // 0 = half of the available memory
  /// Diagonal shift of the factored matrix, relative to the largest spring constant.
  double shift = 1e-6;
};

/// Settings of the BoomerAMG preconditioner (newton_amg, solver/amg_preconditioner.hpp). Its
/// matrix is the factor's (FactorSettings::stencil and ::shift apply to both).
struct AmgSettings {
  /// A CG solve that needs more than this many iterations while bonds have broken since the
  /// set-up (or the lattice is damaged) triggers a new set-up before the next Newton step. Higher
  /// than the factor's: one V-cycle is a weaker preconditioner than a factor, and CG needs ~40
  /// iterations with a fresh hierarchy (docs/solvers.md, "newton-amg").
  int refresh_iterations = 80;
  /// The factor's second rule (FactorSettings::refresh_excess_iterations) for the hierarchy.
  std::int64_t refresh_excess_iterations = 200;
  /// Also set up anew before the first Newton step after any bond broke (the set-up is cheap).
  bool rebuild_after_breaks = false;
};

struct RelaxationSettings {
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
  AmgSettings amg;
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
  /// newton_factor: numeric factorisations done during this relaxation (newton_amg: BoomerAMG
  /// set-ups), and whether the factor could not be used (too big, not positive definite, no
  /// CHOLMOD; a failed set-up), so that ADR ran.
  std::int64_t factorizations = 0;
  bool factor_unavailable = false;
  bool early_exit = false;  // stopped by settings.early_exit (residual above the tolerance)
};

/// Called every `progress_every` iterations with (iteration, residual / reference).
using ProgressCallback = std::function<void(std::int64_t, double)>;
/// Receives one-line notes (factor size and time, fall-backs) for the user's log.
using MessageSink = std::function<void(const std::string&)>;

}  // namespace lpm::solver
