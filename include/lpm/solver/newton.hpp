#pragma once
// The Newton methods (newton_pcg, newton_factor; docs/solvers.md): Newton's method on the exact
// matrix-free tangent, each linear system solved by preconditioned conjugate gradients, the
// preconditioner a strategy (solver/preconditioner.hpp), and ADR (solver/adr.hpp) on the same
// Equilibrium as the fallback when Newton gives up.
#include <memory>
#include <vector>

#include "lpm/solver/adr.hpp"
#include "lpm/solver/equilibrium.hpp"
#include "lpm/solver/preconditioner.hpp"
#include "lpm/solver/solver.hpp"

namespace lpm::solver {

class NewtonSolver final : public Solver {
 public:
  /// `method` names what `preconditioner` makes of it (newton_pcg: DiagonalPreconditioner,
  /// newton_factor: FactorPreconditioner; make_solver pairs them).
  NewtonSolver(config::SolverMethod method, const forces::LatticeView& view,
               const loading::Boundary& boundary, std::unique_ptr<Preconditioner> preconditioner);
  config::SolverMethod method() const override { return method_; }
  RelaxationStats relax(std::vector<double>& displacement, double load_factor,
                        const RelaxationSettings& settings,
                        const ProgressCallback& progress) override;
  bool extrapolates_after_breaks() const override { return false; }
  void refresh_preconditioner(RefreshPolicy policy) override {
    preconditioner_->refresh(equilibrium_, policy);
  }
  PreconditionerBasis preconditioner_basis() const override { return preconditioner_->basis(); }
  void restore_preconditioner(PreconditionerBasis basis) override {
    preconditioner_->restore_basis(std::move(basis));
  }
  const SparseCholesky* factor() const override { return preconditioner_->factor(); }
  const Equilibrium& equilibrium() const override { return equilibrium_; }
  Equilibrium& equilibrium() override { return equilibrium_; }

 private:
  /// The work arrays, allocated on first use (so that making the solver costs no more than ADR).
  void allocate_work();
  /// False if Newton gave up (a stall, no usable preconditioner, negative curvature at once);
  /// `stats` then holds the work done and `u` is back at its starting state (or the best
  /// iterate) for ADR.
  bool relax_newton(std::vector<double>& u, double load_factor, const RelaxationSettings& settings,
                    const ProgressCallback& progress, RelaxationStats& stats);

  config::SolverMethod method_;
  Equilibrium equilibrium_;
  std::unique_ptr<Preconditioner> preconditioner_;
  Adr fallback_;
  std::vector<double> cg_direction_, cg_product_, cg_step_, direction_sums_, cg_preconditioned_,
      start_displacement_, best_displacement_, step_start_residual_;
};

}  // namespace lpm::solver
