#pragma once
// The BoomerAMG preconditioner of newton_amg (docs/solvers.md, "newton-amg"): one V-cycle of
// hypre's algebraic multigrid (solver/boomeramg.hpp) built from the same matrix the factor of
// newton_factor factors (solver/preconditioner.hpp, assemble_preconditioner_matrix), kept across
// rows and increments and set up anew on the factor's triggers. Only in builds with hypre (CMake
// option LPM_WITH_HYPRE); make_solver refuses newton_amg otherwise.
#include <cstdint>
#include <memory>
#include <vector>

#include "lpm/solver/boomeramg.hpp"
#include "lpm/solver/preconditioner.hpp"
#include "lpm/solver/stiffness.hpp"

namespace lpm::solver {

#ifdef LPM_HAVE_HYPRE
class AmgPreconditioner final : public Preconditioner {
 public:
  AmgPreconditioner();
  ~AmgPreconditioner() override;
  /// Sets up if stale (or never set up); false if the hierarchy cannot be used.
  bool prepare(Equilibrium& equilibrium, const std::vector<double>& u,
               const RelaxationSettings& settings, RelaxationStats& stats,
               const MessageSink& note) override;
  void apply(const Equilibrium& equilibrium, const std::vector<double>& r,
             std::vector<double>& z) override;
  /// Many CG iterations with a hierarchy of an earlier state: set up anew before the next step.
  void linear_solve_done(const Equilibrium& equilibrium, int cg_iterations,
                         const RelaxationSettings& settings) override;
  /// RefreshPolicy: set up anew at the next solve after the first breaks (kept), or whenever
  /// bonds broke since the last set-up or the lattice is damaged (every_step: a distributed run).
  void refresh(const Equilibrium& equilibrium, RefreshPolicy policy) override {
    basis_.refresh(equilibrium, policy);
  }
  PreconditionerBasis basis() const override { return basis_.basis(); }
  void restore_basis(PreconditionerBasis basis) override { basis_.restore(std::move(basis)); }

  /// Set-ups so far, and the statistics of the last one (levels, complexities, seconds).
  std::int64_t setups() const { return setups_; }
  const BoomerAmgStats& last_setup() const { return amg_->stats(); }

 private:
  bool build(Equilibrium& equilibrium, const std::vector<double>& u,
             const RelaxationSettings& settings, RelaxationStats& stats, const MessageSink& note);

  std::unique_ptr<BoomerAmg> amg_;
  BlockSparseMatrix matrix_;
  AssembledBasis basis_;  // what the hierarchy is of, and whether it is stale
  std::int64_t setups_ = 0;
};
#endif

}  // namespace lpm::solver
