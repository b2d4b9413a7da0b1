#pragma once
// The solver interface of the run driver: relax a displacement field to equilibrium at a load
// factor. One implementation per method, each in its own file pair (adr, newton; the Newton
// preconditioners in preconditioner, factor_preconditioner and amg_preconditioner), sharing one
// Equilibrium (solver/equilibrium.hpp) by composition; make_solver is the one place that maps a
// method to its implementation. docs/architecture.md says why an abstract class and how to add a
// method.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lpm/config/solver_method.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/loading/boundary.hpp"
#include "lpm/solver/equilibrium.hpp"
#include "lpm/solver/preconditioner_basis.hpp"
#include "lpm/solver/settings.hpp"
#include "lpm/solver/sparse_factor.hpp"

namespace lpm::solver {

class Solver {
 public:
  virtual ~Solver() = default;

  /// The method this solver is (never SolverMethod::automatic).
  virtual config::SolverMethod method() const = 0;
  /// Relax `displacement` (3 per particle; free DOFs are the initial guess) to equilibrium at
  /// load factor λ. Prescribed DOFs are set to λ·target. Throws RunError on divergence.
  virtual RelaxationStats relax(std::vector<double>& displacement, double load_factor,
                                const RelaxationSettings& settings,
                                const ProgressCallback& progress = {}) = 0;
  /// Called by the run driver at the start of every load step: a method that keeps a factor (or
  /// AMG hierarchy) of the stiffness marks it stale as `policy` says (RefreshPolicy).
  virtual void refresh_preconditioner(RefreshPolicy /*policy*/ = RefreshPolicy::kept) {}
  /// What the preconditioner in use was built from (a checkpoint stores it; `none` for methods
  /// without an assembled preconditioner), and a restarted run's: its next build is of `basis`.
  virtual PreconditionerBasis preconditioner_basis() const { return {}; }
  virtual void restore_preconditioner(PreconditionerBasis /*basis*/) {}
  /// Whether the run driver's warm start extrapolates across a load step in which bonds broke.
  /// ADR: yes. Newton: no, it starts from the last equilibrium, where its first step is the
  /// linear predictor itself (docs/solvers.md, "Late rows").
  virtual bool extrapolates_after_breaks() const { return true; }
  /// The factor (estimate, timings) for reports; null for methods without one or before the
  /// first factorisation.
  virtual const SparseCholesky* factor() const { return nullptr; }

  /// The shared machinery: forces, residual, masses at the last evaluated state.
  virtual const Equilibrium& equilibrium() const = 0;
  virtual Equilibrium& equilibrium() = 0;

  /// Internal forces, shell sums at the last evaluated state (the equilibrium after relax()).
  const std::vector<double>& internal_force() const { return equilibrium().internal_force(); }
  const std::vector<double>& shell_sums() const { return equilibrium().shell_sums(); }
  /// Inverse fictitious masses, 3 per particle (0 = frozen), and the masses recomputed from them.
  const std::vector<double>& inverse_masses() const { return equilibrium().inverse_masses(); }
  std::vector<double> masses() const { return equilibrium().masses(); }
  std::int64_t force_evaluations() const { return equilibrium().force_evaluations(); }
  /// After bonds broke: the masses (and, through Equilibrium::bond_state_revision, any factor)
  /// follow the new bond states; `frozen` (1 = detached fragment, empty = none) drops out.
  void set_frozen(std::vector<std::uint8_t> frozen) { equilibrium().set_frozen(std::move(frozen)); }
  void update_masses() { equilibrium().update_masses(); }

  /// Receives one-line notes (factor size and time, fall-backs) for the user's log.
  MessageSink on_message;
};

/// Whether this build can run `method`: all but newton_amg without hypre (CMake option
/// LPM_WITH_HYPRE). newton_factor without CHOLMOD runs: its preconditioner says so and ADR relaxes.
bool method_built(config::SolverMethod method);
/// Throws InputError naming solver.method if !method_built(method).
void require_method_built(config::SolverMethod method);

/// The solver of `method` on the lattice `view` with `boundary` (both must outlive it).
/// SolverMethod::automatic is refused (std::invalid_argument): the run driver resolves it. A
/// method this build lacks is refused as bad input (require_method_built).
std::unique_ptr<Solver> make_solver(config::SolverMethod method, const forces::LatticeView& view,
                                    const loading::Boundary& boundary);

}  // namespace lpm::solver
