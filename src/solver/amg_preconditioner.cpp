// The BoomerAMG preconditioner of newton_amg (solver/amg_preconditioner.hpp, docs/solvers.md
// "newton-amg"): the factor's matrix at the current bond states, handed to hypre, one V-cycle per
// CG iteration. The set-up is seconds where a factorisation is minutes, but one V-cycle is a
// weaker preconditioner than a factor: CG needs tens of iterations instead of a handful.
#include "lpm/solver/amg_preconditioner.hpp"

#ifdef LPM_HAVE_HYPRE

#include <sstream>

namespace lpm::solver {

AmgPreconditioner::AmgPreconditioner() : amg_(std::make_unique<BoomerAmg>()) {}
AmgPreconditioner::~AmgPreconditioner() = default;

bool AmgPreconditioner::prepare(Equilibrium& equilibrium, const std::vector<double>& u,
                                const RelaxationSettings& settings, RelaxationStats& stats,
                                const MessageSink& note) {
  if (settings.amg.rebuild_after_breaks && basis_.bonds_changed(equilibrium)) basis_.mark_stale();
  if (!basis_.stale() && amg_->ready()) return true;
  return build(equilibrium, u, settings, stats, note);
}

void AmgPreconditioner::apply(const Equilibrium& equilibrium, const std::vector<double>& r,
                              std::vector<double>& z) {
  amg_->apply(r.data(), z.data());
  const auto m = 3 * equilibrium.num_particles();
  for (std::size_t k = 0; k < m; ++k)
    if (!equilibrium.is_free(k)) z[k] = 0.0;
}

void AmgPreconditioner::linear_solve_done(const Equilibrium& equilibrium, int cg_iterations,
                                          const RelaxationSettings& settings) {
  basis_.linear_solve_done(equilibrium, cg_iterations, settings.amg.refresh_iterations,
                           settings.amg.refresh_excess_iterations);
}

bool AmgPreconditioner::build(Equilibrium& equilibrium, const std::vector<double>& u,
                              const RelaxationSettings& settings, RelaxationStats& stats,
                              const MessageSink& on_message) {
  const auto note = [&](const std::string& text) {
    if (on_message) on_message(text);
  };
  if (matrix_.num_particles == 0)
    matrix_ = stiffness_pattern(equilibrium.view(), settings.factor.stencil);
  // The matrix of the basis (preconditioner.hpp); a restarted run's first set-up is of the
  // checkpoint's basis.
  basis_.assemble(equilibrium, u, settings.factor.shift, matrix_);
  // A distributed run: this process's owned rows of the whole matrix, numbered in the whole
  // lattice's order, on every process at once (solver/boomeramg.hpp).
  const core::Collective* collective = equilibrium.collective();
  amg_->set_matrix(matrix_, collective ? equilibrium.global_index() : nullptr);
  int error = amg_->setup(BoomerAmgOptions{});
  // Every process gives up together (or none does).
  if (collective) error = static_cast<int>(collective->max(static_cast<double>(error != 0)));
  ++setups_;
  ++stats.factorizations;
  basis_.built(equilibrium, error == 0);
  const auto& s = amg_->stats();
  if (setups_ == 1 || error != 0) {
    std::ostringstream msg;
    msg.precision(3);
    msg << "solver: BoomerAMG of " << static_cast<long long>(amg_->global_dofs()) << " DOFs ("
        << (settings.factor.stencil == Stencil::local ? "local" : "tangent")
        << " stencil): " << s.levels << " levels, operator complexity " << s.operator_complexity
        << ", set-up " << s.setup_seconds << " s";
    if (collective) msg << " (" << collective->size() << " processes)";
    if (error != 0) msg << "; hypre error " << error << ": adr takes over for this step";
    note(msg.str());
  }
  return error == 0;
}

}  // namespace lpm::solver

#endif
