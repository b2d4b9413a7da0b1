// make_solver: the one place that maps a method to its implementation (docs/architecture.md,
// "A solver method").
#include "lpm/solver/solver.hpp"

#include <stdexcept>

#include "lpm/core/error.hpp"
#include "lpm/solver/adr.hpp"
#include "lpm/solver/amg_preconditioner.hpp"
#include "lpm/solver/boomeramg.hpp"
#include "lpm/solver/factor_preconditioner.hpp"
#include "lpm/solver/newton.hpp"
#include "lpm/solver/preconditioner.hpp"

namespace lpm::solver {

bool method_built(config::SolverMethod method) {
  return method != config::SolverMethod::newton_amg || boomeramg_available();
}

void require_method_built(config::SolverMethod method) {
  // newton_factor without CHOLMOD runs (its preconditioner reports the missing factor and ADR
  // relaxes); newton_amg without hypre is refused as bad input, before any work is done.
  if (!method_built(method))
    throw InputError(
        "solver.method: \"newton-amg\" needs hypre BoomerAMG, which this build lacks "
        "(configure with -DLPM_WITH_HYPRE=ON and install libhypre-dev); expected one of the "
        "other methods (adr, newton-pcg, newton-factor, auto)");
}

std::unique_ptr<Solver> make_solver(config::SolverMethod method, const forces::LatticeView& view,
                                    const loading::Boundary& boundary) {
  using config::SolverMethod;
  require_method_built(method);
  switch (method) {
    case SolverMethod::adr:
      return std::make_unique<AdrSolver>(view, boundary);
    case SolverMethod::newton_pcg:
      return std::make_unique<NewtonSolver>(method, view, boundary,
                                            std::make_unique<DiagonalPreconditioner>());
    case SolverMethod::newton_factor:
      return std::make_unique<NewtonSolver>(method, view, boundary,
                                            std::make_unique<FactorPreconditioner>());
    case SolverMethod::newton_amg:
#ifdef LPM_HAVE_HYPRE
      return std::make_unique<NewtonSolver>(method, view, boundary,
                                            std::make_unique<AmgPreconditioner>());
#else
      break;  // refused above
#endif
    case SolverMethod::automatic:
      break;
  }
  // A programming error, not bad input: the parser accepts only the table's names, and the run
  // driver resolves `auto` (app::resolve_solver_method) before it makes a solver.
  throw std::invalid_argument(std::string("make_solver: no solver for method \"") +
                              config::solver_method_name(method) +
                              "\"; the run driver resolves it first");
}

}  // namespace lpm::solver
