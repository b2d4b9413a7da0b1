#pragma once
// Local re-equilibration (docs/solvers.md, "Local re-equilibration"): after bonds break, most of
// the disturbance is near them. Relax a region around the particles whose bonds changed, with the
// rest of the lattice held where it is, by Newton-CG on the region's DOFs alone (matrix-free
// tangent over the region, the Gerschgorin diagonal as the preconditioner); test the whole
// lattice's residual; grow the region while the test fails, up to a share of the lattice. The
// run driver's solver then finishes from the relaxed state, with nothing to do when the test
// already holds. Each region is relaxed in a fixed order over its particles (sorted), so the
// result does not depend on the thread count.
#include <cstdint>
#include <span>
#include <vector>

#include "lpm/solver/equilibrium.hpp"
#include "lpm/solver/settings.hpp"

namespace lpm::solver {

struct LocalSettings {
  int hops = 4;                // the first region: particles within this many intact-bond hops
  int growths = 0;             // then at most this many doublings of the radius
  double max_fraction = 0.25;  // never a region of more than this share of the particles
  // The region is relaxed until its residual fell by this factor (or below a tenth of the whole
  // lattice's tolerance): the ring outside it, which it cannot relax, limits what more would buy.
  double reduction = 0.05;
  int max_newton_steps = 8;
  int max_cg_iterations = 300;  // per Newton step
};

struct LocalStats {
  bool converged = false;  // the whole lattice's residual test holds after the local phase
  int regions = 0;         // regions relaxed (1 + growths done)
  std::size_t region_particles = 0;  // of the last region
  std::int64_t newton_steps = 0, cg_iterations = 0;
  std::int64_t global_evaluations = 0;  // whole-lattice force evaluations (the residual tests)
  double work = 0;                      // local kernel passes, in units of one whole-lattice pass
  double start_residual = 0, residual = 0, reference = 0;  // whole lattice, before and after
};

class LocalRelaxation {
 public:
  /// Relaxes on `equilibrium`'s lattice, masses and frozen particles (a solver's, which must
  /// outlive this object).
  explicit LocalRelaxation(Equilibrium& equilibrium);

  /// Relax `u` around `seeds` (particle indices, ascending) at load factor λ, to settings.tolerance
  /// of the whole lattice's reference. Prescribed DOFs are set to λ·target first.
  LocalStats relax(std::vector<double>& u, double load_factor, std::span<const std::size_t> seeds,
                   const RelaxationSettings& settings, const LocalSettings& local);

  /// The particles of the last region (ascending), for tests.
  const std::vector<std::int32_t>& region() const { return region_; }

 private:
  void build_region(std::span<const std::size_t> seeds, int hops);
  // Forces on the region at u and the region's residual (compact, 3 per region particle);
  // returns its norm.
  double evaluate_region(const std::vector<double>& u, double load_factor);
  // One Newton-CG solve K x = r on the region's free DOFs; returns the CG iterations.
  int solve_region(const std::vector<double>& u, double forcing, int max_iterations);
  // Newton on the region until its residual is below `target`.
  void newton_region(std::vector<double>& u, double load_factor, double target,
                     const LocalSettings& local, LocalStats& stats);
  bool free_dof(std::size_t k) const { return equilibrium_.is_free(k); }
  // The whole-lattice DOF of compact region DOF c (3 per region particle).
  std::size_t global_dof(std::size_t c) const {
    return 3 * static_cast<std::size_t>(region_[c / 3]) + c % 3;
  }

  Equilibrium& equilibrium_;
  std::vector<std::int32_t> hop_;  // per particle: hops from the seeds, -1 = not reached
  std::vector<std::int32_t> region_, with_ring_, visited_;
  std::vector<double> force_, p_, q_, direction_sums_;  // whole-lattice layout
  std::vector<double> residual_, step_, cg_residual_, preconditioned_, start_;  // compact
};

}  // namespace lpm::solver
