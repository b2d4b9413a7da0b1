// The solver interface (solver/solver.hpp): the factory, one equilibrium whichever method, the
// method names of config/solver_method.hpp, and what the run driver relies on between relaxations.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "../support/scenes.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/core/error.hpp"
#include "lpm/solver/boomeramg.hpp"
#include "lpm/solver/solver.hpp"

using namespace lpm;
using config::SolverMethod;

namespace {

// Every method a solver can be made for: the table of config/solver_method.hpp but `auto` and
// the methods this build lacks (newton-amg without hypre).
std::vector<SolverMethod> solver_methods() {
  std::vector<SolverMethod> methods;
  for (const auto& entry : config::kSolverMethods)
    if (entry.method != SolverMethod::automatic && solver::method_built(entry.method))
      methods.push_back(entry.method);
  return methods;
}
const std::vector<SolverMethod> kMethods = solver_methods();

// A [0/90] block with a hole, clamped on the left, pulled on the right and pushed sideways on top:
// prescribed and applied loads, two plies, an awkward geometry.
app::Model pulled_block() {
  std::string scene = test::block_scene(
      9, 8,
      R"([{"material": "IM7", "angle": 0, "thickness": 2}, {"material": "IM7", "angle": 90, "thickness": 2}])",
      R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
          {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.01}},
          {"name": "top", "region": {"box": [[6, 0, 3], [8, 8, 4]]}, "force": {"y": 5}}])");
  const std::string key = R"("width": 8)";
  scene.replace(
      scene.find(key), key.size(),
      R"("width": 8, "cutouts": [{"type": "hole", "center": [4.5, 4.0], "radius": 2.1}])");
  return test::model_from(scene);
}

}  // namespace

TEST_CASE("make_solver gives each method, and refuses auto (the run driver resolves it)") {
  const auto model = pulled_block();
  for (const auto method : kMethods) {
    CAPTURE(config::solver_method_name(method));
    const auto solver = solver::make_solver(method, model.view(), model.boundary);
    REQUIRE(solver != nullptr);
    CHECK(solver->method() == method);
    CHECK(solver->factor() == nullptr);  // no factor before the first newton_factor solve
    CHECK(solver->internal_force().size() == 3 * model.particles.size());
    CHECK(solver->force_evaluations() == 0);
    // The run driver's warm start: only ADR extrapolates across a step in which bonds broke.
    CHECK(solver->extrapolates_after_breaks() == (method == SolverMethod::adr));
  }
  CHECK_THROWS_AS(solver::make_solver(SolverMethod::automatic, model.view(), model.boundary),
                  std::invalid_argument);
  // `auto`: the factor (it fits: 400 particles), else BoomerAMG, else ADR.
  const auto resolved = app::resolve_solver_method(SolverMethod::automatic, model);
  CHECK(resolved == (solver::sparse_factor_available() ? SolverMethod::newton_factor
                     : solver::boomeramg_available()   ? SolverMethod::newton_amg
                                                       : SolverMethod::adr));
  for (const auto method : kMethods) CHECK(app::resolve_solver_method(method, model) == method);
}

TEST_CASE(
    "auto: the factor while it fits and, with hypre, stays small per DOF; else AMG; else ADR") {
  solver::FactorEstimate small, large;
  small.dofs = large.dofs = 1000;
  small.factor_bytes = 0.5 * app::kAmgBeyondFactorBytesPerDof * 1000;
  large.factor_bytes = 2.0 * app::kAmgBeyondFactorBytesPerDof * 1000;
  const double plenty = 1e12, tight = 0.25 * small.factor_bytes;
  using app::choose_automatic;
  // Both libraries: the size per DOF and the memory decide.
  CHECK(choose_automatic(true, true, small, plenty) == SolverMethod::newton_factor);
  CHECK(choose_automatic(true, true, large, plenty) == SolverMethod::newton_amg);
  CHECK(choose_automatic(true, true, small, tight) == SolverMethod::newton_amg);
  // The factor alone: chosen whatever its size (it refuses itself when it does not fit, and ADR
  // runs).
  CHECK(choose_automatic(true, false, large, tight) == SolverMethod::newton_factor);
  CHECK(choose_automatic(false, true, small, plenty) == SolverMethod::newton_amg);
  CHECK(choose_automatic(false, false, small, plenty) == SolverMethod::adr);
}

TEST_CASE("newton-amg: made in a build with hypre, bad input naming solver.method without") {
  const auto model = pulled_block();
  CHECK(solver::method_built(SolverMethod::newton_amg) == solver::boomeramg_available());
  if (solver::boomeramg_available()) {
    const auto solver = solver::make_solver(SolverMethod::newton_amg, model.view(), model.boundary);
    CHECK(solver->method() == SolverMethod::newton_amg);
    return;
  }
  std::string message;
  try {
    solver::make_solver(SolverMethod::newton_amg, model.view(), model.boundary);
  } catch (const InputError& e) {
    message = e.what();
  }
  CAPTURE(message);
  CHECK(message.find("solver.method") != std::string::npos);
  CHECK(message.find("\"newton-amg\"") != std::string::npos);
  CHECK(message.find("-DLPM_WITH_HYPRE=ON") != std::string::npos);
}

TEST_CASE("every method reaches the same equilibrium through the interface") {
  const auto model = pulled_block();
  const std::size_t dofs = 3 * model.particles.size();
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-10;
  std::vector<double> reference_u, reference_f;
  for (const auto method : kMethods) {
    CAPTURE(config::solver_method_name(method));
    const auto solver = solver::make_solver(method, model.view(), model.boundary);
    std::vector<double> u(dofs, 0.0);
    const auto stats = solver->relax(u, 1.0, settings);
    REQUIRE(stats.converged);
    CHECK(stats.residual <= settings.tolerance * stats.reference);
    CHECK(solver->force_evaluations() > 0);
    // Only newton-factor keeps a factor (make_solver pairs the preconditioners right).
    CHECK((solver->factor() != nullptr) ==
          (method == SolverMethod::newton_factor && solver::sparse_factor_available()));
    if (reference_u.empty()) {
      reference_u = u;
      reference_f = solver->internal_force();
      continue;
    }
    double du = 0, u_scale = 0, df = 0, f_scale = 0;
    for (std::size_t k = 0; k < dofs; ++k) {
      du = std::max(du, std::abs(u[k] - reference_u[k]));
      u_scale = std::max(u_scale, std::abs(reference_u[k]));
      df = std::max(df, std::abs(solver->internal_force()[k] - reference_f[k]));
      f_scale = std::max(f_scale, std::abs(reference_f[k]));
    }
    CHECK(u_scale > 0);
    CHECK(du < 1e-6 * u_scale);
    CHECK(df < 1e-5 * f_scale);
  }
}

TEST_CASE("newton-factor: the factor is kept across steps until the first bonds break") {
  if (!solver::sparse_factor_available()) return;
  auto model = pulled_block();
  const auto solver =
      solver::make_solver(SolverMethod::newton_factor, model.view(), model.boundary);
  std::vector<double> u(3 * model.particles.size(), 0.0);
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-9;
  CHECK(solver->relax(u, 1.0, settings).factorizations == 1);
  CHECK(solver->preconditioner_basis().kind == solver::PreconditionerBasis::intact);
  // Same bond states, intact lattice: the step start keeps the factor, under either policy.
  solver->refresh_preconditioner(solver::RefreshPolicy::kept);
  CHECK(solver->relax(u, 1.0, settings).factorizations == 0);
  solver->refresh_preconditioner(solver::RefreshPolicy::every_step);
  CHECK(solver->relax(u, 1.0, settings).factorizations == 0);
  // Masses recomputed without a change of bond states: still the intact lattice's factor.
  solver->set_frozen({});
  solver->refresh_preconditioner(solver::RefreshPolicy::kept);
  CHECK(solver->relax(u, 1.0, settings).factorizations == 0);
  // A bond breaks (the run driver's notice: masses recomputed): kept within the step, refactored
  // at the next step start (the intact -> damaged transition), then kept across steps.
  const std::uint32_t b = model.bonds.row_begin[1];
  model.bonds.state[b] = model.bonds.state[model.bonds.mate(b)] = bonds::kBroken;
  solver->set_frozen({});
  CHECK(solver->relax(u, 1.0, settings).factorizations == 0);
  solver->refresh_preconditioner(solver::RefreshPolicy::kept);
  CHECK(solver->relax(u, 1.0, settings).factorizations == 1);
  const auto basis = solver->preconditioner_basis();
  CHECK(basis.kind == solver::PreconditionerBasis::damaged);
  CHECK(basis.bond_state == model.bonds.state);
  CHECK(basis.displacement.size() == u.size());
  solver->refresh_preconditioner(solver::RefreshPolicy::kept);
  CHECK(solver->relax(u, 0.9, settings).factorizations == 0);
  // The per-step policy (a distributed run): a damaged lattice refactors at every step start.
  solver->refresh_preconditioner(solver::RefreshPolicy::every_step);
  CHECK(solver->relax(u, 0.9, settings).factorizations == 1);
  // A restored basis is factored at the next step, even with nothing stale in this solver's
  // eyes; a restored `none` refactors from the state then.
  solver->restore_preconditioner(basis);
  CHECK(solver->preconditioner_basis() == basis);
  CHECK(solver->relax(u, 0.9, settings).factorizations == 1);
  const auto rebuilt = solver->preconditioner_basis();
  CHECK(rebuilt.displacement == basis.displacement);
  CHECK(rebuilt.bond_state == basis.bond_state);
  CHECK(rebuilt.constrained == basis.constrained);
  // The restored counts of the refresh rule go on (CG solves since the basis was built).
  CHECK(rebuilt.first_cg == basis.first_cg);
  CHECK(rebuilt.excess_cg >= basis.excess_cg);
  solver->restore_preconditioner({});
  CHECK(solver->preconditioner_basis().kind == solver::PreconditionerBasis::none);
  CHECK(solver->relax(u, 0.9, settings).factorizations == 1);
  CHECK(solver->preconditioner_basis().displacement != basis.displacement);
}

TEST_CASE("the method names: one table for the parser, its message and the summary") {
  for (const auto& entry : config::kSolverMethods) {
    CAPTURE(entry.name);
    CHECK(config::solver_method_from_name(entry.name) == entry.method);
    CHECK(std::string(config::solver_method_name(entry.method)) == entry.name);
    std::string scene =
        test::block_scene(4, 4, R"([{"material": "IM7", "thickness": 2}])", test::kMonitor,
                          std::string("{") + test::kIM7 + "}",
                          std::string(R"(, "solver": {"method": ")") + entry.name + "\"}");
    CHECK(config::parse_scene(scene, "test.json").solver.method == entry.method);
  }
  CHECK_FALSE(config::solver_method_from_name("newton").has_value());
  // A name outside the table: refused, naming the key and every valid name.
  const std::string scene =
      test::block_scene(4, 4, R"([{"material": "IM7", "thickness": 2}])", test::kMonitor,
                        std::string("{") + test::kIM7 + "}", R"(, "solver": {"method": "newton"})");
  std::string message;
  try {
    config::parse_scene(scene, "test.json");
  } catch (const InputError& e) {
    message = e.what();
  }
  CAPTURE(message);
  CHECK(message.find("solver.method") != std::string::npos);
  CHECK(message.find("\"newton\"") != std::string::npos);
  for (const auto& entry : config::kSolverMethods)
    CHECK(message.find(std::string("\"") + entry.name + "\"") != std::string::npos);
}
