// The factor preconditioner of newton_factor (docs/solvers.md): the symbolic
// analysis once per run (with its memory estimate and refusal), then the numeric factorisation of
// the material stiffness at the reference geometry while the lattice is intact, or of the current
// tangent (geometric term of tensile bonds only) once bonds have broken.
#include "lpm/solver/factor_preconditioner.hpp"

#include <limits>
#include <sstream>

#include "lpm/core/memory.hpp"

namespace lpm::solver {

namespace {
std::string bytes_text(double bytes) {
  std::ostringstream s;
  s.precision(3);
  if (bytes >= 1e9)
    s << bytes / 1e9 << " GB";
  else
    s << bytes / 1e6 << " MB";
  return s.str();
}
}  // namespace

bool FactorPreconditioner::prepare(Equilibrium& equilibrium, const std::vector<double>& u,
                                   const RelaxationSettings& settings, RelaxationStats& stats,
                                   const MessageSink& note) {
  if (!basis_.stale() && factor_ && factor_->factorized()) return true;
  return build_factor(equilibrium, u, settings, stats, note);
}

void FactorPreconditioner::apply(const Equilibrium& equilibrium, const std::vector<double>& r,
                                 std::vector<double>& z) {
  const auto m = static_cast<std::ptrdiff_t>(3 * equilibrium.num_particles());
  factor_->solve(r.data(), z.data());
  for (std::ptrdiff_t k = 0; k < m; ++k)
    if (!equilibrium.is_free(static_cast<std::size_t>(k))) z[k] = 0.0;
}

void FactorPreconditioner::linear_solve_done(const Equilibrium& equilibrium, int cg_iterations,
                                             const RelaxationSettings& settings) {
  basis_.linear_solve_done(equilibrium, cg_iterations, settings.factor.refresh_iterations,
                           settings.factor.refresh_excess_iterations);
}

bool FactorPreconditioner::build_factor(Equilibrium& equilibrium, const std::vector<double>& u,
                                        const RelaxationSettings& settings, RelaxationStats& stats,
                                        const MessageSink& on_message) {
  if (factor_refused_) return false;
  const auto note = [&](const std::string& text) {
    if (on_message) on_message(text);
  };
  if (!sparse_factor_available()) {
    factor_refused_ = true;
    note("solver: this build has no sparse factor (LPM_WITH_CHOLMOD=OFF); using adr");
    return false;
  }
  const auto& view = equilibrium.view();
  if (!factor_) {
    factor_ = std::make_unique<SparseCholesky>();
    factor_matrix_ = stiffness_pattern(view, settings.factor.stencil);
    const auto est = factor_->analyze(factor_matrix_);
    double limit = settings.factor.memory_limit_bytes;
    if (limit <= 0) {
      const double available = static_cast<double>(core::available_memory_bytes());
      limit = available > 0 ? 0.5 * available : std::numeric_limits<double>::infinity();
    }
    std::ostringstream msg;
    msg << "solver: sparse factor of " << est.dofs << " DOFs ("
        << (settings.factor.stencil == Stencil::local ? "local" : "tangent") << " stencil, "
        << est.ordering << " ordering): " << bytes_text(est.factor_bytes) << ", " << est.flops / 1e9
        << " GFlop per factorisation";
    if (est.factor_bytes > limit) {
      msg << " exceeds the limit of " << bytes_text(limit) << "; using adr instead";
      factor_refused_ = true;
      factor_.reset();
      factor_matrix_ = BlockSparseMatrix{};
      note(msg.str());
      return false;
    }
    note(msg.str());
  }
  // The matrix of the basis (preconditioner.hpp): the reference-geometry material stiffness while
  // intact, the tension-only tangent at u once bonds have broken; a restarted run's first factor
  // is of the checkpoint's basis.
  basis_.assemble(equilibrium, u, settings.factor.shift, factor_matrix_);
  // A long factorisation says so before it starts (CHOLMOD reports no progress of its own): the
  // time from the flop count at the rate of the last one (16 GFlop/s, one BLAS thread, before).
  const double rate = factor_->factorizations() > 0 && factor_->last_factor_seconds() > 0
                          ? factor_->estimate().flops / factor_->last_factor_seconds()
                          : 16e9;
  const double expected_seconds = factor_->estimate().flops / rate;
  if (expected_seconds > 10) {
    std::ostringstream msg;
    msg.precision(3);
    msg << "solver: factorising (" << factor_->estimate().flops / 1e9 << " GFlop, about "
        << expected_seconds << " s)";
    note(msg.str());
  }
  const bool ok = factor_->factorize(factor_matrix_);
  ++stats.factorizations;
  if (factor_->factorizations() == 1) {
    std::ostringstream msg;
    msg.precision(3);
    msg << "solver: first factorisation " << factor_->last_factor_seconds() << " s";
    note(msg.str());
  }
  basis_.built(equilibrium, ok);
  if (!ok) {
    // Not positive definite: a mechanism the fragment search does not catch (a chain of particles
    // hanging by single bonds) or a scene without enough supports. Jacobi-free ADR copes with both.
    note(
        "solver: the stiffness is not positive definite (an unsupported mechanism?); adr takes "
        "over for this step");
  }
  return ok;
}

}  // namespace lpm::solver
