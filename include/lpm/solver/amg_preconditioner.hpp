#pragma once
// The BoomerAMG preconditioner of newton_amg (docs/solvers.md, "newton-amg"): one V-cycle of
// hypre's algebraic multigrid (solver/boomeramg.hpp) built from the same matrix the factor of
// newton_factor factors (solver/preconditioner.hpp, assemble_preconditioner_matrix), kept across
// rows and increments and set up anew on the factor's triggers. Only in builds with hypre (CMake
// option LPM_WITH_HYPRE); make_solver refuses newton_amg otherwise.
#include <cstdint>
#include <limits>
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
  /// Set up anew at the next solve if bonds broke since the last set-up or the lattice is damaged
  /// (its matrix then depends on the state), so the hierarchy in use at the start of any step is
  /// that of the step's starting state, as in a restarted run (bitwise restarts).
  void refresh(const Equilibrium& equilibrium) override;

  /// Set-ups so far, and the statistics of the last one (levels, complexities, seconds).
  std::int64_t setups() const { return setups_; }
  const BoomerAmgStats& last_setup() const { return amg_->stats(); }

 private:
  bool build(Equilibrium& equilibrium, const std::vector<double>& u,
             const RelaxationSettings& settings, RelaxationStats& stats, const MessageSink& note);
  bool bonds_changed_since_setup(const Equilibrium& equilibrium) const {
    return equilibrium.bond_state_revision() != built_revision_;
  }

  std::unique_ptr<BoomerAmg> amg_;
  BlockSparseMatrix matrix_;
  std::vector<std::uint8_t> constrained_;
  bool stale_ = true;
  bool damaged_ = false;  // some bond was broken at the last set-up
  std::int64_t setups_ = 0;
  // Equilibrium::bond_state_revision at the last set-up (none yet: no revision matches).
  std::uint64_t built_revision_ = std::numeric_limits<std::uint64_t>::max();
};
#endif

}  // namespace lpm::solver
