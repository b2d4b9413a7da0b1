#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <limits>

#include "../support/scenes.hpp"
#include "lpm/core/error.hpp"
#include "lpm/solver/solver.hpp"

using namespace lpm;

namespace {

using config::SolverMethod;

// A single-ply block whose two outer particle layers on every face follow a homogeneous strain;
// the interior is free. The exact equilibrium is the homogeneous field (the interior particles and
// their partners all have complete neighbourhoods), so relaxation must find it from u = 0.
struct PatchProblem {
  app::Model model;
  double strain[3][3];
  explicit PatchProblem(const std::string& material_json, const char* angle = "0")
      : model(test::model_from(test::block_scene(
            8, 8, std::string(R"([{"material": "M", "angle": )") + angle + R"(, "thickness": 8}])",
            test::kMonitor, "{\"M\": " + material_json + "}"))) {
    const double e[3][3] = {{1e-4, 2e-5, -3e-5}, {2e-5, -4e-5, 1e-5}, {-3e-5, 1e-5, 6e-5}};
    auto& bc = model.boundary;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) strain[a][b] = e[a][b];
    for (std::size_t i = 0; i < model.particles.size(); ++i) {
      const auto* s = &model.particles.site[3 * i];
      bool outer = false;
      for (int a = 0; a < 3; ++a) outer = outer || s[a] < 2 || s[a] > 5;
      for (int a = 0; a < 3; ++a) {
        bc.dof_kind[3 * i + a] = outer ? loading::kPrescribed : loading::kFree;
        bc.prescribed_displacement[3 * i + a] = exact(i, a);
      }
    }
  }
  double exact(std::size_t i, int a) const {
    double v = 0;
    for (int b = 0; b < 3; ++b) v += strain[a][b] * model.particles.position[3 * i + b];
    return v;
  }
};

const char* kIM7 = R"({ "E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
  "nu12": 0.32, "nu13": 0.32, "nu23": 0.30 })";

}  // namespace

TEST_CASE("relaxation recovers a homogeneous strain in the interior (displacement patch test)") {
  for (const char* material :
       {kIM7, R"({"E": 70000, "nu": 0.33})", R"({"E": 70000, "nu": 0.25})"}) {
    CAPTURE(material);
    for (auto method : {SolverMethod::adr, SolverMethod::newton_pcg, SolverMethod::newton_factor}) {
      CAPTURE(static_cast<int>(method));
      PatchProblem p(material, "90");
      const auto relax = solver::make_solver(method, p.model.view(), p.model.boundary);
      std::vector<double> u(3 * p.model.particles.size(), 0.0);
      solver::RelaxationSettings settings;
      settings.tolerance = 1e-10;
      const auto stats = relax->relax(u, 1.0, settings);
      REQUIRE(stats.converged);
      MESSAGE("iterations: " << stats.iterations);
      double worst = 0, scale = 0;
      for (std::size_t i = 0; i < p.model.particles.size(); ++i)
        for (int a = 0; a < 3; ++a) {
          worst = std::max(worst, std::abs(u[3 * i + a] - p.exact(i, a)));
          scale = std::max(scale, std::abs(p.exact(i, a)));
        }
      CHECK(worst < 1e-7 * scale);
    }
  }
}

TEST_CASE("relaxation gives bitwise identical results for 1 and 2 threads") {
  PatchProblem p(kIM7);
  std::vector<std::vector<double>> results;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const auto relax = solver::make_solver(SolverMethod::adr, p.model.view(), p.model.boundary);
    std::vector<double> u(3 * p.model.particles.size(), 0.0);
    solver::RelaxationSettings settings;
    settings.tolerance = 1e-8;
    relax->relax(u, 0.7, settings);
    results.push_back(u);
  }
  omp_set_num_threads(omp_get_num_procs());
  CHECK(std::memcmp(results[0].data(), results[1].data(), results[0].size() * sizeof(double)) == 0);
}

TEST_CASE("iteration limit is reported, not hidden, a non-finite state is a RunError") {
  PatchProblem p(kIM7);
  std::unique_ptr<solver::Solver> relax;
  std::vector<double> u(3 * p.model.particles.size(), 0.0);
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-12;
  settings.max_iterations = 5;
  for (auto method : {SolverMethod::adr, SolverMethod::newton_pcg, SolverMethod::newton_factor}) {
    relax = solver::make_solver(method, p.model.view(), p.model.boundary);
    std::fill(u.begin(), u.end(), 0.0);
    const auto stats = relax->relax(u, 1.0, settings);
    CHECK_FALSE(stats.converged);
    CHECK(stats.iterations >= 5);
    CHECK(stats.iterations <= 6);  // the last evaluation reports the true residual
    CHECK(stats.residual > settings.tolerance * stats.reference);
  }
  std::fill(u.begin(), u.end(), std::numeric_limits<double>::quiet_NaN());
  CHECK_THROWS_AS(relax->relax(u, 1.0, settings), RunError);
}

TEST_CASE(
    "fictitious masses bound the stiffness: an undamped step never grows the energy of the "
    "stiffest mode") {
  // Gerschgorin masses must make max eig(M^-1 K) <= 4. Estimate the largest eigenvalue of M^-1 K by
  // power iteration with finite-difference K·v on a free cross-ply block, under each free-face
  // rule (the mirror rule's cross couplings raise the face rows' bounds).
  for (const char* rule : {"\"off\"", "\"twin\"", "\"mirror\""}) {
    CAPTURE(rule);
    auto m = test::model_from(test::with_face_rule(
        test::block_scene(
            6, 5,
            R"([{"material": "IM7", "angle": 0, "thickness": 2}, {"material": "IM7", "angle": 90, "thickness": 2}])",
            test::kMonitor),
        rule));
    const auto relax = solver::make_solver(SolverMethod::adr, m.view(), m.boundary);
    const std::size_t n = m.particles.size();
    const auto& inverse_mass = relax->inverse_masses();
    std::vector<double> v = test::random_field(3 * n, 1.0, 11), sums(4 * n), f0(3 * n), f1(3 * n),
                        u(3 * n, 0.0);
    forces::internal_forces(m.view(), u.data(), sums.data(), f0.data());
    double lambda = 0;
    const double h = 1e-7;
    for (int it = 0; it < 300; ++it) {
      double norm = 0;
      for (double x : v) norm += x * x;
      norm = std::sqrt(norm);
      for (auto& x : v) x /= norm;
      for (std::size_t k = 0; k < 3 * n; ++k) u[k] = h * v[k];
      forces::internal_forces(m.view(), u.data(), sums.data(), f1.data());
      double rayleigh = 0;
      for (std::size_t k = 0; k < 3 * n; ++k) {
        const double Kv = -(f1[k] - f0[k]) / h;
        v[k] = Kv * inverse_mass[k];
        rayleigh += (u[k] / h) * v[k];
      }
      lambda = rayleigh;
    }
    MESSAGE("largest eigenvalue of M^-1 K (" << std::string(rule) << "): " << lambda);
    CHECK(lambda > 1.0);  // the bound is not absurdly loose
    CHECK(lambda <= 4.0);
  }
}

TEST_CASE(
    "newton-pcg: a stalled Newton iteration hands over to ADR instead of stopping with iterations "
    "left") {
  // Regression: Newton steps were capped at 50 and the solver then returned "not converged" with
  // most of max_iterations unused, which the run driver reported as "did not converge in
  // max_iterations iterations". Now a stall (or the cap) continues with ADR from Newton's state.
  PatchProblem p(kIM7);
  const auto relax =
      solver::make_solver(SolverMethod::newton_pcg, p.model.view(), p.model.boundary);
  const std::size_t dofs = 3 * p.model.particles.size();
  solver::RelaxationSettings settings;

  SUBCASE("the step cap is reached: ADR finishes and converges") {
    settings.tolerance = 1e-10;
    settings.max_newton_steps = 1;  // one Newton step cannot reach 1e-10 from rest
    std::vector<double> u(dofs, 0.0);
    const auto stats = relax->relax(u, 1.0, settings);
    CHECK(stats.converged);
    CHECK(stats.newton_stalled);
    CHECK(stats.fell_back_to_adr);
    // One step on the exact tangent, then the cap again for the modified Newton method it goes on
    // with (solver/newton.cpp), then ADR.
    CHECK(stats.newton_steps == 2);
    CHECK(stats.residual <= settings.tolerance * stats.reference);
    // Same equilibrium as plain ADR, to the tolerance.
    std::vector<double> v(dofs, 0.0);
    const auto adr = solver::make_solver(SolverMethod::adr, p.model.view(), p.model.boundary);
    REQUIRE(adr->relax(v, 1.0, settings).converged);
    double diff = 0, scale = 0;
    for (std::size_t k = 0; k < dofs; ++k)
      diff = std::max(diff, std::abs(u[k] - v[k])), scale = std::max(scale, std::abs(v[k]));
    CHECK(diff < 1e-7 * scale);
  }

  SUBCASE("Newton stalls on its own floor, ADR goes below it") {
    // Measured: Newton-PCG stops gaining (the recursively updated CG residual drifts from the true
    // one) well above the floor ADR reaches on this block; before, this ended "not converged".
    settings.tolerance = 1e-18;
    settings.max_iterations = 20000;
    std::vector<double> u(dofs, 0.0);
    const auto stats = relax->relax(u, 1.0, settings);
    MESSAGE("Newton steps " << stats.newton_steps << ", iterations " << stats.iterations
                            << ", relative residual " << stats.residual / stats.reference);
    CHECK(stats.newton_stalled);
    CHECK(stats.fell_back_to_adr);
    CHECK(stats.newton_steps < 50);  // detected as a stall, not by the cap
    CHECK(stats.converged);
    CHECK(stats.iterations < settings.max_iterations);
  }

  SUBCASE("an unreachable tolerance: not converged only once max_iterations are used") {
    settings.tolerance = 0;  // nothing but an exactly zero residual would do
    settings.max_iterations = 3000;
    std::vector<double> u(dofs, 0.0);
    const auto stats = relax->relax(u, 1.0, settings);
    CHECK_FALSE(stats.converged);
    CHECK(
        stats.fell_back_to_adr);  // a stall, or CG meeting a zero curvature on a vanishing residual
    CHECK(stats.iterations >=
          settings.max_iterations);  // so "did not converge in max_iterations" is true
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < p.model.particles.size(); ++i)
      for (int a = 0; a < 3; ++a) {
        worst = std::max(worst, std::abs(u[3 * i + a] - p.exact(i, a)));
        scale = std::max(scale, std::abs(p.exact(i, a)));
      }
    CHECK(worst < 1e-9 * scale);  // and the state is still the equilibrium to round-off
  }
}

TEST_CASE(
    "above the parallel threshold: forces and both solvers bitwise identical for 1 and 2 threads") {
  // The patch block above is smaller than core::kParallelMinParticles, so it runs serially; this
  // cross-ply block (24 x 24 x 16 = 9216 particles) takes the OpenMP paths: the blocked force pass,
  // ADR's fused per-block reduction, the fixed-order dot products of Newton-PCG.
  const std::string plies =
      R"([{"material": "IM7", "angle": 0, "thickness": 8}, {"material": "IM7", "angle": 90, "thickness": 8}])";
  const std::string boundary =
      R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
    {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.02}, "fix": ["y", "z"]}])";
  // Under each free-face rule (their kernels are separate code paths).
  for (const char* rule : {"\"off\"", "\"twin\"", "\"mirror\""}) {
    CAPTURE(rule);
    auto m =
        test::model_from(test::with_face_rule(test::block_scene(24, 24, plies, boundary), rule));
    REQUIRE(m.bonds.weight.empty() != (std::string(rule) == "\"twin\""));
    REQUIRE(m.bonds.ghosts.empty() != (std::string(rule) == "\"mirror\""));
    REQUIRE(static_cast<std::ptrdiff_t>(m.particles.size()) > core::kParallelMinParticles);
    const std::size_t n = m.particles.size();
    const auto field = test::random_field(3 * n, 0.01, 9);
    std::vector<SolverMethod> methods = {SolverMethod::adr, SolverMethod::newton_pcg,
                                         SolverMethod::newton_factor};
    if (solver::method_built(SolverMethod::newton_amg)) methods.push_back(SolverMethod::newton_amg);
    std::vector<std::vector<double>> forces, results;  // results[threads - 1][method]
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::vector<double> sums(forces::kShellSumStride * n), f(3 * n);
      forces::internal_forces(m.view(), field.data(), sums.data(), f.data());
      forces.push_back(f);
      for (auto method : methods) {
        const auto relax = solver::make_solver(method, m.view(), m.boundary);
        std::vector<double> u(3 * n, 0.0);
        solver::RelaxationSettings settings;
        settings.tolerance = 1e-12;
        settings.max_iterations =
            40;  // a fixed amount of work through every parallel loop (not converged)
        const auto stats = relax->relax(u, 1.0, settings);
        REQUIRE((stats.iterations >= 40 || stats.converged));
        results.push_back(u);
      }
    }
    omp_set_num_threads(omp_get_num_procs());
    CHECK(forces[0] == forces[1]);
    // ADR, Newton-PCG, Newton with the factor preconditioner (its factorisation included), and
    // with BoomerAMG (its assembly and set-up included) when built.
    for (std::size_t k = 0; k < methods.size(); ++k) {
      CAPTURE(config::solver_method_name(methods[k]));
      CHECK(std::memcmp(results[k].data(), results[methods.size() + k].data(),
                        results[k].size() * sizeof(double)) == 0);
    }
  }
}

TEST_CASE("newton-factor: a factor that would not fit is refused before it is computed, ADR runs") {
  PatchProblem p(kIM7);
  const auto relax =
      solver::make_solver(SolverMethod::newton_factor, p.model.view(), p.model.boundary);
  std::vector<std::string> notes;
  relax->on_message = [&](const std::string& text) { notes.push_back(text); };
  std::vector<double> u(3 * p.model.particles.size(), 0.0);
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-9;
  settings.factor.memory_limit_bytes = 1000;  // far below any factor
  const auto stats = relax->relax(u, 1.0, settings);
  CHECK(stats.converged);
  CHECK(stats.factor_unavailable);
  CHECK(stats.fell_back_to_adr);
  CHECK(stats.factorizations == 0);
  CHECK(relax->factor() == nullptr);
  REQUIRE(!notes.empty());
  CHECK(notes[0].find("exceeds the limit") != std::string::npos);
  CHECK(notes[0].find("using adr") != std::string::npos);
  // With room for it: factored once, a handful of iterations, the same equilibrium.
  const auto relax2 =
      solver::make_solver(SolverMethod::newton_factor, p.model.view(), p.model.boundary);
  std::vector<double> v(u.size(), 0.0);
  settings.factor.memory_limit_bytes = 0;
  const auto s2 = relax2->relax(v, 1.0, settings);
  CHECK(s2.converged);
  CHECK_FALSE(s2.fell_back_to_adr);
  CHECK(s2.factorizations == 1);
  CHECK(s2.iterations < 40);
  double diff = 0, scale = 0;
  for (std::size_t k = 0; k < u.size(); ++k)
    diff = std::max(diff, std::abs(u[k] - v[k])), scale = std::max(scale, std::abs(u[k]));
  CHECK(diff < 1e-6 * scale);
  // A second relaxation with the same bond states reuses the factor.
  const auto s3 = relax2->relax(v, 1.0, settings);
  CHECK(s3.factorizations == 0);
}

TEST_CASE("early exit: asked once below its tolerance, stops only when it says so") {
  for (auto method : {SolverMethod::adr, SolverMethod::newton_factor}) {
    CAPTURE(static_cast<int>(method));
    PatchProblem p(kIM7);
    const auto relax = solver::make_solver(method, p.model.view(), p.model.boundary);
    const std::size_t dofs = 3 * p.model.particles.size();
    solver::RelaxationSettings settings;
    settings.tolerance = 1e-10;
    settings.early_exit_tolerance = 1e-3;
    int asked = 0;
    for (const bool stop : {true, false}) {
      CAPTURE(stop);
      asked = 0;
      settings.early_exit = [&](const std::vector<double>& force) {
        ++asked;
        CHECK(force.size() == dofs);
        return stop;
      };
      std::vector<double> u(dofs, 0.0);
      const auto stats = relax->relax(u, 1.0, settings);
      CHECK(asked == 1);
      CHECK(stats.converged);
      CHECK(stats.early_exit == stop);
      if (stop) {
        CHECK(stats.residual <= 1e-3 * stats.reference);
        CHECK(stats.residual > settings.tolerance * stats.reference);
      } else {
        CHECK(stats.residual <= settings.tolerance * stats.reference);
      }
    }
  }
}
