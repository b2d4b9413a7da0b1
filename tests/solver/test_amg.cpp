// newton-amg (solver/amg_preconditioner.hpp): the BoomerAMG-preconditioned Newton method against
// the other methods on a cracked cross-ply, and its set-up policy. Compiled only in builds with
// hypre (CMake option LPM_WITH_HYPRE); the other builds test that newton-amg is refused
// (tests/solver/test_solver.cpp, tests/app/test_cli.cpp).
#include <doctest/doctest.h>

#ifdef LPM_HAVE_HYPRE

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "../support/scenes.hpp"
#include "lpm/solver/amg_preconditioner.hpp"
#include "lpm/solver/newton.hpp"
#include "lpm/solver/solver.hpp"

using namespace lpm;
using config::SolverMethod;

namespace {

// A [0/90] block 12 × 6 × 4 (2 layers per ply), clamped on the left and pulled on the right, with
// a transverse crack through the 90° ply across the whole width at x = 6: every bond between two
// 90° particles that crosses the plane is broken at both ends, and the 0° ply bridges it, as
// after the first cracks of a failure run.
app::Model cracked_cross_ply(int nx = 12, int ny = 6) {
  auto model = test::model_from(test::block_scene(
      nx, ny,
      R"([{"material": "IM7", "angle": 0, "thickness": 2}, {"material": "IM7", "angle": 90, "thickness": 2}])",
      R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
          {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.01}}])"));
  const double plane = 0.5 * nx;
  std::size_t broken = 0;
  for (std::size_t i = 0; i < model.particles.size(); ++i)
    for (std::uint32_t e = model.bonds.row_begin[i]; e < model.bonds.row_begin[i + 1]; ++e) {
      const auto j = static_cast<std::size_t>(model.bonds.neighbour[e]);
      const bool transverse_ply = model.particles.ply[i] == 1 && model.particles.ply[j] == 1;
      const double side_i = model.particles.position[3 * i] - plane;
      const double side_j = model.particles.position[3 * j] - plane;
      if (transverse_ply && side_i * side_j < 0) model.bonds.state[e] = bonds::kBroken, ++broken;
    }
  REQUIRE(broken > 0);
  return model;
}

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}

double max_abs(const std::vector<double>& a) {
  double d = 0;
  for (double x : a) d = std::max(d, std::abs(x));
  return d;
}

}  // namespace

TEST_CASE("newton-amg reaches the equilibrium of adr and newton-factor on a cracked cross-ply") {
  const auto model = cracked_cross_ply();
  const std::size_t dofs = 3 * model.particles.size();
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-10;
  std::vector<std::vector<double>> u, f;
  for (auto method : {SolverMethod::adr, SolverMethod::newton_factor, SolverMethod::newton_amg}) {
    CAPTURE(config::solver_method_name(method));
    const auto solver = solver::make_solver(method, model.view(), model.boundary);
    std::vector<double> x(dofs, 0.0);
    const auto stats = solver->relax(x, 1.0, settings);
    REQUIRE(stats.converged);
    CHECK(stats.residual <= settings.tolerance * stats.reference);
    if (method == SolverMethod::newton_amg) {
      // BoomerAMG did the work: set up once, no fallback, a Newton iteration's worth of CG.
      CHECK(stats.factorizations == 1);
      CHECK_FALSE(stats.fell_back_to_adr);
      CHECK_FALSE(stats.factor_unavailable);
      CHECK(stats.iterations < 400);
      MESSAGE("newton-amg: " << stats.newton_steps << " Newton steps, " << stats.iterations
                             << " iterations");
    }
    u.push_back(x);
    f.push_back(solver->internal_force());
  }
  const double u_scale = max_abs(u[0]), f_scale = max_abs(f[0]);
  REQUIRE(u_scale > 0);
  for (std::size_t m = 1; m < u.size(); ++m) {
    CAPTURE(m);
    CHECK(max_abs_difference(u[m], u[0]) < 1e-6 * u_scale);
    CHECK(max_abs_difference(f[m], f[0]) < 1e-5 * f_scale);
  }
}

TEST_CASE("newton-amg: a damaged lattice keeps its hierarchy across steps (or, per step, not)") {
  auto model = cracked_cross_ply();
  const auto solver = solver::make_solver(SolverMethod::newton_amg, model.view(), model.boundary);
  std::vector<double> u(3 * model.particles.size(), 0.0);
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-9;
  CHECK(solver->relax(u, 1.0, settings).factorizations == 1);
  CHECK(solver->preconditioner_basis().kind == solver::PreconditionerBasis::damaged);
  // Kept across the step start (RefreshPolicy::kept, a single process's run).
  solver->refresh_preconditioner(solver::RefreshPolicy::kept);
  CHECK(solver->relax(u, 1.0, settings).factorizations == 0);
  // A distributed run's policy: a damaged lattice's matrix is the tangent of the state, so every
  // step starts anew.
  solver->refresh_preconditioner(solver::RefreshPolicy::every_step);
  CHECK(solver->relax(u, 1.0, settings).factorizations == 1);
  // Within a step the hierarchy is kept, also after bonds broke (the set-up policy measured in
  // docs/solvers.md, "newton-amg"), unless CG then needs many iterations.
  CHECK(solver->relax(u, 0.9, settings).factorizations == 0);
  solver->set_frozen({});  // masses recomputed, bond states unchanged: nothing to rebuild
  settings.amg.rebuild_after_breaks = true;
  CHECK(solver->relax(u, 0.8, settings).factorizations == 0);
  // A bond breaks: set up anew only with rebuild_after_breaks.
  std::uint32_t b = 0;
  while (model.bonds.state[b] != bonds::kIntact) ++b;
  model.bonds.state[b] = model.bonds.state[model.bonds.mate(b)] = bonds::kBroken;
  solver->set_frozen({});
  settings.amg.rebuild_after_breaks = false;
  CHECK(solver->relax(u, 0.8, settings).factorizations == 0);
  settings.amg.rebuild_after_breaks = true;
  CHECK(solver->relax(u, 0.7, settings).factorizations == 1);
  CHECK(solver->relax(u, 0.7, settings).factorizations == 0);
}

TEST_CASE("newton-amg: an intact lattice keeps one hierarchy across steps") {
  auto model = test::model_from(test::block_scene(
      8, 6,
      R"([{"material": "IM7", "angle": 0, "thickness": 2}, {"material": "IM7", "angle": 90, "thickness": 2}])",
      R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
          {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.01}}])"));
  const auto solver = solver::make_solver(SolverMethod::newton_amg, model.view(), model.boundary);
  std::vector<double> u(3 * model.particles.size(), 0.0);
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-9;
  CHECK(solver->relax(u, 0.5, settings).factorizations == 1);
  solver->refresh_preconditioner();  // same bond states, reference-geometry matrix: kept
  CHECK(solver->relax(u, 1.0, settings).factorizations == 0);
}

#endif
