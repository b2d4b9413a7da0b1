// Local re-equilibration (solver/local.hpp) and the subset kernels it runs on
// (forces::internal_forces_on, forces::apply_tangent_on): the kernels on a region must give the
// whole-lattice kernels' values there while reading nothing beyond the region's ring; a local
// relaxation must move only the region's free DOFs, lower the whole lattice's residual, and, when
// the region is the whole lattice, reach the same equilibrium as a global solver.
#include <doctest/doctest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <vector>

#include "../support/scenes.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/solver/local.hpp"
#include "lpm/solver/solver.hpp"

using namespace lpm;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

app::Model holed_cross_ply(const std::string& rule, const std::string& boundary = test::kMonitor) {
  std::string scene = test::block_scene(
      9, 8,
      R"([{"material": "IM7", "angle": 0, "thickness": 2}, {"material": "IM7", "angle": 90, "thickness": 2}])",
      boundary);
  scene = test::with_face_rule(scene, rule);
  const std::string key = R"("width": 8)";
  scene.replace(
      scene.find(key), key.size(),
      R"("width": 8, "cutouts": [{"type": "hole", "center": [4.5, 4.0], "radius": 2.1}])");
  auto m = test::model_from(scene);
  for (std::uint32_t b = 5; b < m.bonds.num_bond_ends(); b += 29) {
    m.bonds.state[b] = bonds::kBroken;
    m.bonds.state[m.bonds.mate(b)] = bonds::kBroken;
  }
  return m;
}

// The particles with x below `x_max` (the region), and those plus their intact-bond neighbours,
// found here from the bond table directly.
struct Region {
  std::vector<std::int32_t> particles, with_ring;
};
Region left_part(const app::Model& m, double x_max) {
  Region r;
  std::set<std::int32_t> ring;
  for (std::size_t i = 0; i < m.particles.size(); ++i) {
    if (m.particles.position[3 * i] >= x_max) continue;
    r.particles.push_back(static_cast<std::int32_t>(i));
    ring.insert(static_cast<std::int32_t>(i));
    for (auto b = m.bonds.row_begin[i]; b < m.bonds.row_begin[i + 1]; ++b)
      if (m.bonds.state[b] == bonds::kIntact) ring.insert(m.bonds.neighbour[b]);
  }
  r.with_ring.assign(ring.begin(), ring.end());
  return r;
}

}  // namespace

TEST_CASE("subset kernels: forces and K·p on a region equal the whole lattice's there") {
  for (const char* rule : {"false", "true", "\"mirror\""}) {
    CAPTURE(rule);
    const auto m = holed_cross_ply(rule);
    const std::size_t n = m.particles.size();
    const auto view = m.view();
    const auto region = left_part(m, 3.0);
    REQUIRE(region.particles.size() > 20);
    REQUIRE(region.with_ring.size() > region.particles.size());
    REQUIRE(region.with_ring.size() < n);
    const auto u = test::random_field(3 * n, 0.02, 31);
    std::vector<double> sums(forces::kShellSumStride * n), f(3 * n);
    forces::internal_forces(view, u.data(), sums.data(), f.data());

    // Shell sums and forces start as NaN: whatever the subset kernels read outside what they
    // compute would show.
    std::vector<double> sub_sums(sums.size(), kNaN), sub_f(3 * n, kNaN);
    forces::internal_forces_on(view, region.with_ring, region.particles, u.data(), sub_sums.data(),
                               sub_f.data());
    double worst = 0, scale = 0;
    for (auto i : region.particles)
      for (int a = 0; a < 3; ++a) {
        const std::size_t k = 3 * static_cast<std::size_t>(i) + a;
        worst = std::max(worst, std::abs(sub_f[k] - f[k]));
        scale = std::max(scale, std::abs(f[k]));
      }
    CHECK(worst == 0.0);  // the same arithmetic in the same order
    CHECK(scale > 0);
    // Nothing outside the region's forces was written.
    CHECK(std::isnan(sub_f[3 * static_cast<std::size_t>(region.with_ring.back()) + 0]) ==
          (m.particles.position[3 * (static_cast<std::size_t>(region.with_ring.back()))] >= 3.0));

    // K·p with p on the region's particles only.
    auto p = test::random_field(3 * n, 1.0, 32);
    for (std::size_t i = 0; i < n; ++i)
      if (m.particles.position[3 * i] >= 3.0) p[3 * i] = p[3 * i + 1] = p[3 * i + 2] = 0.0;
    std::vector<double> Kp(3 * n), dsums(sums.size());
    forces::apply_tangent(view, u.data(), sums.data(), p.data(), dsums.data(), Kp.data());
    std::vector<double> sub_Kp(3 * n, kNaN), sub_dsums(sums.size(), kNaN);
    // The shell sums outside the region's ring are garbage: only the ring's may be read.
    std::vector<double> ring_sums(sums.size(), kNaN);
    for (auto i : region.with_ring)
      for (int s = 0; s < forces::kShellSumStride; ++s)
        ring_sums[forces::kShellSumStride * static_cast<std::size_t>(i) + s] =
            sums[forces::kShellSumStride * static_cast<std::size_t>(i) + s];
    forces::apply_tangent_on(view, region.with_ring, region.particles, u.data(), ring_sums.data(),
                             p.data(), sub_dsums.data(), sub_Kp.data());
    worst = scale = 0;
    for (auto i : region.particles)
      for (int a = 0; a < 3; ++a) {
        const std::size_t k = 3 * static_cast<std::size_t>(i) + a;
        worst = std::max(worst, std::abs(sub_Kp[k] - Kp[k]));
        scale = std::max(scale, std::abs(Kp[k]));
      }
    CHECK(worst == 0.0);
    CHECK(scale > 0);
  }
}

namespace {
// The holed block clamped on the left and pulled on the right, relaxed to equilibrium; then a few
// bonds near its middle break.
struct Broken {
  app::Model model;
  std::vector<double> u;
  std::vector<std::size_t> seeds;
};
Broken pulled_and_broken(const std::string& rule) {
  Broken r{
      holed_cross_ply(rule, R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
          {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.01}}])"),
      {},
      {}};
  auto& m = r.model;
  const std::size_t n = m.particles.size();
  r.u.assign(3 * n, 0.0);
  auto solver = solver::make_solver(config::SolverMethod::newton_pcg, m.view(), m.boundary);
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-9;
  REQUIRE(solver->relax(r.u, 1.0, settings).converged);
  // Break every intact bond of the particle nearest (2, 1, 1): a hole in the stress field.
  std::size_t centre = 0;
  double best = 1e9;
  for (std::size_t i = 0; i < n; ++i) {
    const double d =
        std::hypot(m.particles.position[3 * i] - 2.0, m.particles.position[3 * i + 1] - 1.0,
                   m.particles.position[3 * i + 2] - 1.0);
    if (d < best) best = d, centre = i;
  }
  std::set<std::size_t> seeds{centre};
  for (auto b = m.bonds.row_begin[centre]; b < m.bonds.row_begin[centre + 1]; ++b) {
    if (m.bonds.state[b] != bonds::kIntact) continue;
    m.bonds.state[b] = bonds::kBroken;
    m.bonds.state[m.bonds.mate(b)] = bonds::kBroken;
    seeds.insert(static_cast<std::size_t>(m.bonds.neighbour[b]));
  }
  r.seeds.assign(seeds.begin(), seeds.end());
  return r;
}
}  // namespace

TEST_CASE("local re-equilibration moves only the region and lowers the whole lattice's residual") {
  for (const char* rule : {"false", "\"mirror\""}) {
    CAPTURE(rule);
    auto b = pulled_and_broken(rule);
    auto& m = b.model;
    const std::size_t n = m.particles.size();
    auto solver = solver::make_solver(config::SolverMethod::newton_pcg, m.view(), m.boundary);
    solver->update_masses();  // the broken bonds
    solver::LocalRelaxation local(solver->equilibrium());
    solver::RelaxationSettings settings;
    settings.tolerance = 1e-9;
    solver::LocalSettings ls;
    ls.hops = 2;
    ls.growths = 0;
    ls.max_fraction = 1.0;
    auto u = b.u;
    const auto stats = local.relax(u, 1.0, b.seeds, settings, ls);
    CHECK(stats.regions == 1);
    CHECK(!stats.converged);
    CHECK(stats.newton_steps >= 1);
    CHECK(stats.residual < 0.5 * stats.start_residual);
    const auto& region = local.region();
    REQUIRE(!region.empty());
    CHECK(region.size() < n / 2);
    std::vector<char> in_region(n, 0);
    for (auto i : region) in_region[static_cast<std::size_t>(i)] = 1;
    // Every seed but the particle that lost all its bonds (no mass: it takes no part).
    std::size_t seeds_in = 0;
    for (auto s : b.seeds) seeds_in += in_region[s];
    CHECK(seeds_in == b.seeds.size() - 1);
    std::size_t moved = 0;
    for (std::size_t k = 0; k < 3 * n; ++k) {
      const bool free = m.boundary.dof_kind[k] == loading::kFree;
      if (!in_region[k / 3] || !free) {
        CHECK(u[k] == b.u[k]);  // bitwise: held
      } else if (u[k] != b.u[k]) {
        ++moved;
      }
    }
    CHECK(moved > region.size());  // most of the region's DOFs moved
  }
}

TEST_CASE("local re-equilibration over the whole lattice reaches a global solver's equilibrium") {
  auto b = pulled_and_broken("false");
  auto& m = b.model;
  const std::size_t n = m.particles.size();
  solver::RelaxationSettings settings;
  settings.tolerance = 1e-7;
  // Reference: the global solver from the broken state.
  auto reference = b.u;
  {
    auto solver = solver::make_solver(config::SolverMethod::newton_pcg, m.view(), m.boundary);
    REQUIRE(solver->relax(reference, 1.0, settings).converged);
  }
  auto solver = solver::make_solver(config::SolverMethod::newton_pcg, m.view(), m.boundary);
  solver::LocalRelaxation local(solver->equilibrium());
  solver::LocalSettings ls;
  ls.hops = 1000;  // every particle reachable
  ls.growths = 0;
  ls.max_fraction = 1.0;
  ls.max_newton_steps = 30;
  ls.reduction = 1e-12;
  ls.max_cg_iterations = 2000;
  auto u = b.u;
  const auto stats = local.relax(u, 1.0, b.seeds, settings, ls);
  CHECK(stats.converged);
  CHECK(stats.residual <= settings.tolerance * stats.reference);
  double diff = 0, scale = 0;
  for (std::size_t k = 0; k < 3 * n; ++k) {
    diff = std::max(diff, std::abs(u[k] - reference[k]));
    scale = std::max(scale, std::abs(reference[k]));
  }
  CHECK(diff < 1e-5 * scale);
  // The global solver finds nothing left to do.
  const auto after = solver->relax(u, 1.0, settings);
  CHECK(after.converged);
  CHECK(after.iterations == 1);
}

TEST_CASE(
    "local re-equilibration above the parallel threshold: bitwise the same for 1 and 2 threads") {
  // A [0/90] block of 24 × 24 × 16 = 9 216 particles, so that a region of most of it runs the
  // subset kernels' OpenMP loops (core::kParallelMinParticles = 8 192).
  auto m = test::model_from(test::block_scene(
      24, 24,
      R"([{"material": "IM7", "angle": 0, "thickness": 8}, {"material": "IM7", "angle": 90, "thickness": 8}])",
      R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
          {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.02}}])"));
  const std::size_t n = m.particles.size();
  REQUIRE(n > 9000);
  std::vector<std::vector<double>> results;
  std::vector<std::size_t> regions;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    auto solver = solver::make_solver(config::SolverMethod::newton_pcg, m.view(), m.boundary);
    solver::LocalRelaxation local(solver->equilibrium());
    solver::RelaxationSettings settings;
    settings.tolerance = 1e-9;
    solver::LocalSettings ls;
    ls.hops = 30;
    ls.growths = 0;
    ls.max_fraction = 1.0;
    ls.max_newton_steps = 2;
    const std::vector<std::size_t> seeds{n / 2, n / 2 + 1};
    std::vector<double> u(3 * n, 0.0);
    const auto stats = local.relax(u, 1.0, seeds, settings, ls);
    CHECK(stats.newton_steps >= 1);
    regions.push_back(stats.region_particles);
    results.push_back(u);
  }
  omp_set_num_threads(omp_get_num_procs());
  CHECK(regions[0] > 8192);
  CHECK(regions[0] == regions[1]);
  CHECK(std::memcmp(results[0].data(), results[1].data(), results[0].size() * sizeof(double)) == 0);
}
