// The force kernel against the energy it must derive from (finite differences), Newton's third
// law, objectivity, and the homogeneous-strain patch test against C:ε (docs/theory.md §2, §5, §7).
#include <doctest/doctest.h>

#include <cmath>

#include "../support/scenes.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/material/orthotropic.hpp"

using namespace lpm;

namespace {

const std::string kCrossPly =
    R"([{"material": "IM7", "angle": 0, "thickness": 2}, {"material": "IM7", "angle": 90, "thickness": 2}])";

double energy_at(const app::Model& m, const std::vector<double>& u) {
  std::vector<double> sums(forces::kShellSumStride * m.particles.size());
  forces::compute_shell_sums(m.view(), u.data(), sums.data());
  return forces::strain_energy(m.view(), u.data(), sums.data());
}

void check_against_finite_differences(app::Model& m, double amplitude) {
  const std::size_t n = m.particles.size();
  auto u = test::random_field(3 * n, amplitude, 42);
  std::vector<double> sums(forces::kShellSumStride * n), f(3 * n);
  forces::internal_forces(m.view(), u.data(), sums.data(), f.data());
  const double h = 1e-6;
  double worst = 0, scale = 0;
  for (std::size_t k = 0; k < 3 * n; ++k) scale = std::max(scale, std::abs(f[k]));
  for (std::size_t k = 0; k < 3 * n; k += 7) {  // a spread sample of DOFs
    auto up = u, um = u;
    up[k] += h;
    um[k] -= h;
    const double numeric = -(energy_at(m, up) - energy_at(m, um)) / (2 * h);
    worst = std::max(worst, std::abs(numeric - f[k]));
  }
  INFO("max |f - (-dE/du)| = " << worst << ", max |f| = " << scale);
  CHECK(worst < 1e-6 * scale);
}

}  // namespace

TEST_CASE(
    "forces are minus the gradient of the energy (cross-ply, tensor and cyclic closure, broken "
    "bonds)") {
  for (const char* closure : {"tensor", "cyclic"}) {
    CAPTURE(closure);
    std::string mat = std::string("{") + lpm::test::kIM7;
    mat.insert(mat.size() - 1, std::string(", \"closure\": \"") + closure + "\"");
    mat += "}";
    auto m = test::model_from(test::block_scene(5, 4, kCrossPly, test::kMonitor, mat));
    check_against_finite_differences(m, 0.02);
    // Break a few bonds (both ends), the energy and forces must stay consistent.
    for (std::uint32_t b = 3; b < m.bonds.num_bond_ends(); b += 37) {
      m.bonds.state[b] = bonds::kBroken;
      m.bonds.state[m.bonds.mate(b)] = bonds::kBroken;
    }
    check_against_finite_differences(m, 0.02);
  }
}

TEST_CASE("the per-particle shortcut T_ij*S_i is not what the kernel computes") {
  // Guard against the non-variational form (docs/theory.md §5): with nonzero T the symmetric form's
  // forces must be derivable from the energy, which the FD test checks; here we only check that
  // the nonlocal terms matter at all, so the FD test is not passing trivially.
  auto m = test::model_from(test::block_scene(4, 4, kCrossPly, test::kMonitor));
  const std::size_t n = m.particles.size();
  auto u = test::random_field(3 * n, 0.02, 7);
  std::vector<double> sums(forces::kShellSumStride * n), f(3 * n), f_local(3 * n);
  forces::internal_forces(m.view(), u.data(), sums.data(), f.data());
  std::fill(sums.begin(), sums.end(), 0.0);
  auto local_only = m.constants;
  std::fill(local_only.T.begin(), local_only.T.end(), 0.0);
  forces::compute_internal_forces(forces::make_view(m.bonds, m.particles.ply.data(), n, local_only),
                                  u.data(), sums.data(), f_local.data());
  double diff = 0, mag = 0;
  for (std::size_t k = 0; k < 3 * n; ++k) {
    diff = std::max(diff, std::abs(f[k] - f_local[k]));
    mag = std::max(mag, std::abs(f[k]));
  }
  CHECK(diff > 1e-3 * mag);
}

TEST_CASE(
    "internal forces balance: zero net force and zero net moment, zero force under rigid motion") {
  auto m = test::model_from(test::block_scene(5, 3, kCrossPly, test::kMonitor));
  const std::size_t n = m.particles.size();
  auto u = test::random_field(3 * n, 0.05, 3);
  std::vector<double> sums(forces::kShellSumStride * n), f(3 * n);
  forces::internal_forces(m.view(), u.data(), sums.data(), f.data());
  double F[3] = {0, 0, 0}, M[3] = {0, 0, 0}, scale = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double x[3];
    for (int a = 0; a < 3; ++a) x[a] = m.particles.position[3 * i + a] + u[3 * i + a];
    for (int a = 0; a < 3; ++a)
      F[a] += f[3 * i + a], scale = std::max(scale, std::abs(f[3 * i + a]));
    M[0] += x[1] * f[3 * i + 2] - x[2] * f[3 * i + 1];
    M[1] += x[2] * f[3 * i + 0] - x[0] * f[3 * i + 2];
    M[2] += x[0] * f[3 * i + 1] - x[1] * f[3 * i + 0];
  }
  for (int a = 0; a < 3; ++a) {
    CHECK(std::abs(F[a]) < 1e-10 * scale * static_cast<double>(n));
    CHECK(std::abs(M[a]) < 1e-9 * scale * static_cast<double>(n));
  }
  // A finite rigid rotation (30° about an oblique axis) plus a translation: no force, no energy.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  for (std::size_t i = 0; i < n; ++i) {
    const double* X = &m.particles.position[3 * i];
    const double y = c * X[1] - s * X[2], z = s * X[1] + c * X[2];
    u[3 * i] = 0.3;
    u[3 * i + 1] = y - X[1] - 0.2;
    u[3 * i + 2] = z - X[2] + 0.1;
  }
  forces::internal_forces(m.view(), u.data(), sums.data(), f.data());
  for (double v : f) CHECK(std::abs(v) < 1e-9);
  CHECK(std::abs(energy_at(m, u)) < 1e-12);
}

TEST_CASE(
    "patch test: a homogeneous strain gives the virial stress C:eps in the bulk of a 0 and a 90 "
    "ply") {
  // Deep interior particles of a homogeneously strained block must carry exactly σ = C:ε
  // (docs/theory.md §3 constants, §7 virial), for a generic orthotropic ply and both closures.
  const std::string generic =
      R"({"G": { "E1": 140000, "E2": 11000, "E3": 9000, "G12": 5500, "G13": 4800,
    "G23": 3600, "nu12": 0.28, "nu13": 0.31, "nu23": 0.42, "closure": "CLOSURE" }})";
  for (const char* closure : {"tensor", "cyclic"}) {
    for (double angle : {0.0, 90.0}) {
      CAPTURE(closure);
      CAPTURE(angle);
      std::string mats = generic;
      mats.replace(mats.find("CLOSURE"), 7, closure);
      const std::string plies =
          R"([{"material": "G", "angle": )" + std::to_string(angle) + R"(, "thickness": 7}])";
      auto m = test::model_from(test::block_scene(7, 7, plies, test::kMonitor, mats));
      const double eps[6] = {1.1e-6, -0.7e-6, 0.4e-6,
                             0.9e-6, -0.5e-6, 0.6e-6};  // Voigt, engineering shear
      const double E[3][3] = {{eps[0], eps[5] / 2, eps[4] / 2},
                              {eps[5] / 2, eps[1], eps[3] / 2},
                              {eps[4] / 2, eps[3] / 2, eps[2]}};
      const std::size_t n = m.particles.size();
      std::vector<double> u(3 * n), sums(forces::kShellSumStride * n), stress(6 * n);
      for (std::size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
          u[3 * i + a] = 0;
          for (int b = 0; b < 3; ++b) u[3 * i + a] += E[a][b] * m.particles.position[3 * i + b];
        }
      forces::compute_shell_sums(m.view(), u.data(), sums.data());
      forces::virial_stress(m.view(), u.data(), sums.data(), m.particle_volume(), stress.data());
      const auto& spec = m.scene.materials[0];
      const auto C = material::rotate_about_z(material::stiffness_matrix(spec.constants), angle);
      Eigen::Matrix<double, 6, 1> e;
      for (int k = 0; k < 6; ++k) e[k] = eps[k];
      const Eigen::Matrix<double, 6, 1> expected = C * e;
      int checked = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const auto* site = &m.particles.site[3 * i];
        bool deep = true;
        for (int a = 0; a < 3; ++a) deep = deep && site[a] >= 2 && site[a] <= 4;
        if (!deep) continue;
        ++checked;
        for (int k = 0; k < 6; ++k) {
          CAPTURE(k);
          CHECK(stress[6 * i + k] ==
                doctest::Approx(expected[k]).epsilon(2e-5).scale(expected.norm()));
        }
      }
      CHECK(checked == 27);
    }
  }
}

TEST_CASE(
    "a ply with k3 < 0 has a negative-energy checkerboard mode (why the stability check exists)") {
  // Build the constants of an unstable ply directly (the model refuses such a material) and show
  // the zone-corner mode u ∝ (-1)^(i+j+k) e2 lowers the energy (docs/theory.md §4).
  auto m = test::model_from(test::block_scene(
      8, 8, R"([{"material": "IM7", "angle": 0, "thickness": 8}])", test::kMonitor));
  material::EngineeringConstants bad{171420, 9080, 9080, 7170, 7170,
                                     3500,   0.32, 0.32, 0.30};  // T300/5208-like
  const auto springs =
      material::spring_constants(material::stiffness_matrix(bad), 0.5, material::Closure::tensor);
  REQUIRE(springs.k[1] < 0);
  CHECK(!material::stability_violation(springs, bad).empty());
  CHECK(material::stability_violation(springs, bad).find("G23 > G12/2") != std::string::npos);
  m.constants = bonds::make_bond_constants(0.5, {springs}, {0.0});
  const std::size_t n = m.particles.size();
  std::vector<double> u(3 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto* s = &m.particles.site[3 * i];
    u[3 * i + 1] = ((s[0] + s[1] + s[2]) % 2 ? 1e-4 : -1e-4);
  }
  CHECK(energy_at(m, u) < 0);
  // And with the real (stable) IM7 constants the same mode costs energy.
  auto good = test::model_from(test::block_scene(
      8, 8, R"([{"material": "IM7", "angle": 0, "thickness": 8}])", test::kMonitor));
  CHECK(energy_at(good, u) > 0);
}

TEST_CASE("the matrix-free tangent K·p equals the directional derivative of the forces") {
  auto m = test::model_from(test::block_scene(5, 4, kCrossPly, test::kMonitor));
  for (std::uint32_t b = 5; b < m.bonds.num_bond_ends(); b += 41) {
    m.bonds.state[b] = bonds::kBroken;
    m.bonds.state[m.bonds.mate(b)] = bonds::kBroken;
  }
  const std::size_t n = m.particles.size();
  const auto u =
      test::random_field(3 * n, 0.05, 5);  // finite deformation: the geometric term matters
  const auto p = test::random_field(3 * n, 1.0, 6);
  std::vector<double> sums(forces::kShellSumStride * n), dsums(sums.size()), Kp(3 * n), fp(3 * n),
      fm(3 * n);
  forces::compute_shell_sums(m.view(), u.data(), sums.data());
  forces::apply_tangent(m.view(), u.data(), sums.data(), p.data(), dsums.data(), Kp.data());
  const double h = 1e-6;
  std::vector<double> up(u), um(u);
  for (std::size_t k = 0; k < 3 * n; ++k) up[k] += h * p[k], um[k] -= h * p[k];
  std::vector<double> s2(sums.size());
  forces::internal_forces(m.view(), up.data(), s2.data(), fp.data());
  forces::internal_forces(m.view(), um.data(), s2.data(), fm.data());
  double worst = 0, scale = 0;
  for (std::size_t k = 0; k < 3 * n; ++k) {
    const double numeric = -(fp[k] - fm[k]) / (2 * h);
    worst = std::max(worst, std::abs(numeric - Kp[k]));
    scale = std::max(scale, std::abs(Kp[k]));
  }
  INFO("max |K·p - FD| = " << worst << " of " << scale);
  CHECK(worst < 1e-6 * scale);
}
