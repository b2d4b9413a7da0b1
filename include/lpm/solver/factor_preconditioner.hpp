#pragma once
// The factor preconditioner of newton_factor (docs/solvers.md): a sparse Cholesky factor of the
// assembled stiffness (solver/stiffness.hpp, solver/sparse_factor.hpp) at the bond states and
// displacement of its basis (solver/preconditioner_basis.hpp), kept across rows and increments and
// refreshed when bonds have broken and CG needs many iterations.
#include <cstdint>
#include <memory>
#include <vector>

#include "lpm/solver/preconditioner.hpp"
#include "lpm/solver/sparse_factor.hpp"
#include "lpm/solver/stiffness.hpp"

namespace lpm::solver {

class FactorPreconditioner final : public Preconditioner {
 public:
  /// Factors if stale (or never factored); false if the factor cannot be used.
  bool prepare(Equilibrium& equilibrium, const std::vector<double>& u,
               const RelaxationSettings& settings, RelaxationStats& stats,
               const MessageSink& note) override;
  void apply(const Equilibrium& equilibrium, const std::vector<double>& r,
             std::vector<double>& z) override;
  /// Many CG iterations with a factor of an earlier state: refactor before the next step.
  void linear_solve_done(const Equilibrium& equilibrium, int cg_iterations,
                         const RelaxationSettings& settings) override;
  /// RefreshPolicy: refactor at the next solve after the first breaks (kept), or whenever bonds
  /// broke since the last factor or the lattice is damaged (every_step).
  void refresh(const Equilibrium& equilibrium, RefreshPolicy policy) override {
    basis_.refresh(equilibrium, policy);
  }
  PreconditionerBasis basis() const override { return basis_.basis(); }
  void restore_basis(PreconditionerBasis basis) override { basis_.restore(std::move(basis)); }
  const SparseCholesky* factor() const override { return factor_ ? factor_.get() : nullptr; }

 private:
  /// Assemble and factor the stiffness at the current bond states. False if it cannot be used.
  bool build_factor(Equilibrium& equilibrium, const std::vector<double>& u,
                    const RelaxationSettings& settings, RelaxationStats& stats,
                    const MessageSink& on_message);

  std::unique_ptr<SparseCholesky> factor_;
  BlockSparseMatrix factor_matrix_;
  AssembledBasis basis_;  // what the factor is of, and whether it is stale
  bool factor_refused_ = false;
};

}  // namespace lpm::solver
