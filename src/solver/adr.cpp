// Adaptive dynamic relaxation (method adr, docs/solvers.md): the explicit damped update with the
// Gerschgorin fictitious masses of equilibrium.cpp and one global damping coefficient from a
// Rayleigh quotient, all its per-step reductions fused into the force pass in fixed block order.
#include "lpm/solver/adr.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "lpm/core/error.hpp"
#include "lpm/core/reduce.hpp"

namespace lpm::solver {

namespace {
// ADR's per-step work on one block of particles, fused into the force pass (forces::BlockEpilogue):
// the residual r = f + λ f_ext on free DOFs and the step's reduction
//   [0] ‖r‖², [1] ‖reactions‖², [2] ‖applied‖², [3] uᵀ K̃ u, [4] uᵀu
// (K̃ = the diagonal stiffness estimate −Δr/(m v) of the Rayleigh quotient for the damping). The
// previous r is read from `residual` before it is overwritten. Per-block partials added in block
// order afterwards: bitwise independent of the thread count.
struct AdrBlock {
  const std::uint8_t* kind;
  const double *applied, *inverse_mass, *velocity, *u, *force;
  double* residual;
  std::array<double, 5>* partial;
  double load_factor;
  bool first;

  static void run(void* self, std::size_t lo, std::size_t hi) {
    const auto& c = *static_cast<const AdrBlock*>(self);
    std::array<double, 5> acc{};
    for (std::size_t k = 3 * lo; k < 3 * hi; ++k) {
      if (c.kind[k] == loading::kPrescribed) {
        acc[1] += c.force[k] * c.force[k];
        c.residual[k] = 0.0;
        continue;
      }
      const double fa = c.load_factor * c.applied[k];
      const double r = c.inverse_mass[k] > 0 ? c.force[k] + fa : 0.0;
      acc[0] += r * r;
      acc[2] += fa * fa;
      if (!c.first && c.velocity[k] != 0.0) {
        const double stiffness = -(r - c.residual[k]) * c.inverse_mass[k] / c.velocity[k];
        acc[3] += c.u[k] * stiffness * c.u[k];
        acc[4] += c.u[k] * c.u[k];
      }
      c.residual[k] = r;
    }
    c.partial[lo / core::kReductionBlock] = acc;
  }
};
}  // namespace

Adr::Adr(Equilibrium& equilibrium)
    : equilibrium_(equilibrium),
      velocity_(3 * equilibrium.num_particles()),
      block_sums_((equilibrium.num_particles() + core::kReductionBlock - 1) /
                  core::kReductionBlock) {}

std::array<double, 5> Adr::evaluate(const std::vector<double>& u, double load_factor, bool first) {
  const auto& boundary = equilibrium_.boundary();
  AdrBlock block{boundary.dof_kind.data(),
                 boundary.applied_force.data(),
                 equilibrium_.inverse_masses().data(),
                 velocity_.data(),
                 u.data(),
                 equilibrium_.internal_force().data(),
                 equilibrium_.residual().data(),
                 block_sums_.data(),
                 load_factor,
                 first};
  equilibrium_.evaluate_forces(u, forces::BlockEpilogue{&AdrBlock::run, &block});
  std::array<double, 5> total{};
  if (const auto* collective = equilibrium_.collective()) {
    // The one damping coefficient of every process (docs/distributed.md): the blocks summed in
    // global block order, the same bits as on one process.
    collective->sum_blocks(block_sums_.empty() ? nullptr : block_sums_.front().data(),
                           block_sums_.size(), 5, total.data());
    return total;
  }
  for (const auto& p : block_sums_)
    for (int k = 0; k < 5; ++k) total[k] += p[k];
  return total;
}

RelaxationStats Adr::relax(std::vector<double>& u, double load_factor,
                           const RelaxationSettings& settings, const ProgressCallback& progress,
                           std::int64_t iterations_so_far) {
  const auto& kind = equilibrium_.boundary().dof_kind;
  const auto m = static_cast<std::ptrdiff_t>(3 * equilibrium_.num_particles());
  std::fill(velocity_.begin(), velocity_.end(), 0.0);

  RelaxationStats stats;
  double initial_residual = -1;
  for (std::int64_t iter = iterations_so_far;; ++iter) {
    // Forces, residual and the step's one fixed-order reduction in one pass (evaluate).
    const bool first = iter == iterations_so_far;
    if (const auto* collective = equilibrium_.collective())
      collective->exchange_ghosts(u.data(), 3);
    const auto totals = evaluate(u, load_factor, first);
    const double residual = std::sqrt(totals[0]);
    const double reference = std::max({std::sqrt(totals[1]), std::sqrt(totals[2]),
                                       equilibrium_.force_scale(), settings.reference_floor});
    stats.iterations = iter;
    stats.residual = residual;
    stats.reference = reference;
    // Non-finite forces may sit on prescribed DOFs only (a bond of zero length between two
    // prescribed particles): then the reactions, i.e. the reference, are what is not finite.
    if (!std::isfinite(residual) || !std::isfinite(reference)) {
      std::ostringstream msg;
      msg << "relaxation diverged: the residual became " << residual << " (reactions "
          << std::sqrt(totals[1]) << ") after " << iter << " iterations (non-finite forces)";
      throw RunError(msg.str());
    }
    if (initial_residual < 0) initial_residual = std::max(residual, reference);
    if (residual > 1e10 * initial_residual) {
      std::ostringstream msg;
      msg << "relaxation diverged: the residual grew from " << initial_residual << " to "
          << residual << " in " << iter << " iterations";
      throw RunError(msg.str());
    }
    if (residual <= settings.tolerance * reference) {
      stats.converged = true;
      return stats;
    }
    if (equilibrium_.take_early_exit(settings, residual, reference)) {
      stats.converged = stats.early_exit = true;
      return stats;
    }
    if (iter >= settings.max_iterations) return stats;
    if (settings.stop && settings.stop->load(std::memory_order_relaxed) != 0) {
      stats.interrupted = true;
      return stats;
    }
    if (progress && settings.progress_every > 0 && iter % settings.progress_every == 0 && iter > 0)
      progress(iter, residual / reference);

    double damping = 0.0;
    if (!first && totals[4] > 0 && totals[3] > 0)
      damping = std::min(2.0 * std::sqrt(totals[3] / totals[4]), 1.99);
    const double a = first ? 0.0 : (2.0 - damping) / (2.0 + damping);
    const double b = first ? 0.5 : 2.0 / (2.0 + damping);
    double* __restrict v = velocity_.data();
    double* __restrict x = u.data();
    const double* __restrict r = equilibrium_.residual().data();
    const double* __restrict w = equilibrium_.inverse_masses().data();
    const std::uint8_t* __restrict kd = kind.data();
#pragma omp parallel for simd schedule(static) if (m > 3 * core::kParallelMinParticles)
    for (std::ptrdiff_t k = 0; k < m; ++k) {
      // Prescribed and massless DOFs keep v = 0 and u unchanged (r = 0 there as well).
      const bool moves = kd[k] != loading::kPrescribed && w[k] > 0;
      const double vk = a * v[k] + b * (r[k] * w[k]);
      v[k] = moves ? vk : v[k];
      x[k] = moves ? x[k] + vk : x[k];
    }
  }
}

AdrSolver::AdrSolver(const forces::LatticeView& view, const loading::Boundary& boundary)
    : equilibrium_(view, boundary), adr_(equilibrium_) {}

RelaxationStats AdrSolver::relax(std::vector<double>& u, double load_factor,
                                 const RelaxationSettings& settings,
                                 const ProgressCallback& progress) {
  equilibrium_.begin_relaxation(u, load_factor, settings);
  return adr_.relax(u, load_factor, settings, progress, 0);
}

}  // namespace lpm::solver
