// The surface correction (lattice.surface_correction, docs/surface_correction.md): bond ends whose
// particle lacks the collinear opposite neighbour count twice. Checked here independently of how it
// is implemented: forces stay the exact gradient of the energy (finite differences) and the tangent
// their derivative; a finite block under a homogeneous strain stores exactly the continuum energy
// ½ ε:C:ε per volume (every particle, faces, edges and corners included), and a uniaxial stress
// state is an equilibrium with traction-free faces. Without the correction both fail.
#include <doctest/doctest.h>

#include <cmath>

#include "../support/scenes.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/material/orthotropic.hpp"

using namespace lpm;

namespace {

const std::string kGeneric =
    R"({"G": { "E1": 140000, "E2": 11000, "E3": 9000, "G12": 5500, "G13": 4800,
  "G23": 3600, "nu12": 0.28, "nu13": 0.31, "nu23": 0.42 }})";

double energy_at(const app::Model& m, const std::vector<double>& u) {
  std::vector<double> sums(forces::kShellSumStride * m.particles.size());
  forces::compute_shell_sums(m.view(), u.data(), sums.data());
  return forces::strain_energy(m.view(), u.data(), sums.data());
}

std::vector<double> homogeneous(const app::Model& m, const double E[3][3]) {
  const std::size_t n = m.particles.size();
  std::vector<double> u(3 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) u[3 * i + a] += E[a][b] * m.particles.position[3 * i + b];
  return u;
}

}  // namespace

TEST_CASE(
    "surface correction: forces are minus the gradient of the energy, the tangent their "
    "derivative (cross-ply with a hole, broken bonds)") {
  auto m = test::model_from(test::with_surface_correction(test::holed_cross_ply_scene()));
  REQUIRE(!m.bonds.weight.empty());
  std::size_t doubled = 0;
  for (auto w : m.bonds.weight) doubled += (w & 1);
  CHECK(doubled > 0);
  const std::size_t n = m.particles.size();
  for (int pass = 0; pass < 2; ++pass) {
    CAPTURE(pass);
    if (pass == 1)  // break a spread of bonds (both ends): the correction weights stay as built
      for (std::uint32_t b = 5; b < m.bonds.num_bond_ends(); b += 29) {
        m.bonds.state[b] = bonds::kBroken;
        m.bonds.state[m.bonds.mate(b)] = bonds::kBroken;
      }
    auto u = test::random_field(3 * n, 0.02, 11);
    std::vector<double> sums(forces::kShellSumStride * n), f(3 * n);
    forces::internal_forces(m.view(), u.data(), sums.data(), f.data());
    double worst = 0, scale = 0;
    for (double v : f) scale = std::max(scale, std::abs(v));
    const double h = 1e-6;
    for (std::size_t k = 0; k < 3 * n; k += 5) {
      auto up = u, um = u;
      up[k] += h;
      um[k] -= h;
      worst = std::max(worst, std::abs(-(energy_at(m, up) - energy_at(m, um)) / (2 * h) - f[k]));
    }
    INFO("max |f + dE/du| = " << worst << ", max |f| = " << scale);
    CHECK(worst < 1e-6 * scale);
    // Tangent: K·p against the central difference of the forces along p.
    const auto p = test::random_field(3 * n, 1.0, 12);
    std::vector<double> Kp(3 * n), dsums(forces::kShellSumStride * n), fp(3 * n), fm(3 * n);
    forces::apply_tangent(m.view(), u.data(), sums.data(), p.data(), dsums.data(), Kp.data());
    auto up = u, um = u;
    for (std::size_t k = 0; k < 3 * n; ++k) up[k] += h * p[k], um[k] -= h * p[k];
    std::vector<double> sp(sums.size()), sm(sums.size());
    forces::internal_forces(m.view(), up.data(), sp.data(), fp.data());
    forces::internal_forces(m.view(), um.data(), sm.data(), fm.data());
    double worst_t = 0, scale_t = 0;
    for (std::size_t k = 0; k < 3 * n; ++k) {
      const double numeric = -(fp[k] - fm[k]) / (2 * h);
      worst_t = std::max(worst_t, std::abs(numeric - Kp[k]));
      scale_t = std::max(scale_t, std::abs(Kp[k]));
    }
    INFO("max |K p - FD| = " << worst_t << ", max |K p| = " << scale_t);
    CHECK(worst_t < 1e-6 * scale_t);
  }
}

TEST_CASE(
    "surface correction: under a homogeneous strain every particle off the block's edges stores "
    "exactly the continuum energy density") {
  const double eps[6] = {1.1e-6, -0.7e-6, 0.4e-6, 0.9e-6, -0.5e-6, 0.6e-6};  // Voigt
  const double E[3][3] = {{eps[0], eps[5] / 2, eps[4] / 2},
                          {eps[5] / 2, eps[1], eps[3] / 2},
                          {eps[4] / 2, eps[3] / 2, eps[2]}};
  Eigen::Matrix<double, 6, 1> e;
  for (int k = 0; k < 6; ++k) e[k] = eps[k];
  for (const char* closure : {"tensor", "cyclic"}) {
    CAPTURE(closure);
    std::string mats = kGeneric;
    mats.insert(mats.size() - 2, std::string(R"(, "closure": ")") + closure + "\"");
    // A 0/90 stack of 3 + 3 layers on a 6 × 5 footprint: most particles are on a face.
    const std::string plies =
        R"([{"material": "G", "angle": 0, "thickness": 3}, {"material": "G", "angle": 90, "thickness": 3}])";
    double worst_face[2] = {0, 0}, worst_edge = 0, total_error[2] = {0, 0};
    for (const bool on : {true, false}) {
      const auto m = test::model_from(
          test::with_surface_correction(test::block_scene(6, 5, plies, test::kMonitor, mats), on));
      const auto u = homogeneous(m, E);
      const std::size_t n = m.particles.size();
      std::vector<double> sums(forces::kShellSumStride * n), energy(n);
      forces::compute_shell_sums(m.view(), u.data(), sums.data());
      forces::particle_energy(m.view(), u.data(), sums.data(), energy.data());
      const auto& spec = m.scene.materials[0];
      double total = 0, expected_total = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const double angle = m.plies[m.particles.ply[i]].angle;
        const auto C = material::rotate_about_z(material::stiffness_matrix(spec.constants), angle);
        const double expected = 0.5 * e.dot(C * e) * m.particle_volume();
        const int n_axes[3] = {m.grid.nx, m.grid.ny, m.grid.nz};
        int boundary_axes = 0;  // on how many pairs of faces this particle lies
        for (int a = 0; a < 3; ++a) {
          const int k = m.particles.site[3 * i + a];
          boundary_axes += (k == 0 || k == n_axes[a] - 1);
        }
        const double error = std::abs(energy[i] / expected - 1);
        if (boundary_axes <= 1)
          worst_face[on ? 0 : 1] = std::max(worst_face[on ? 0 : 1], error);
        else if (on)
          worst_edge = std::max(worst_edge, error);
        total += energy[i];
        expected_total += expected;
      }
      total_error[on ? 0 : 1] = std::abs(total / expected_total - 1);
    }
    INFO("interior and face particles, worst relative error with / without the correction: "
         << worst_face[0] << " / " << worst_face[1]
         << "; edge and corner particles (lines with no bond on either side cannot be "
            "compensated): "
         << worst_edge << "; whole block: " << total_error[0] << " / " << total_error[1]);
    CHECK(worst_face[0] < 1e-5);  // geometric nonlinearity at ε ~ 1e-6
    CHECK(worst_face[1] > 1e-2);  // the uncorrected lattice is soft at its faces
    CHECK(worst_edge < 0.25);
    CHECK(total_error[0] < 0.1 * total_error[1]);
  }
}

TEST_CASE(
    "surface correction: a uniaxial stress state is an equilibrium at traction-free faces, with "
    "the loaded faces held as grips") {
  // UD block 8 × 6 × 5 of the generic ply at 0° and at 90°, x faces prescribed in x (grips);
  // ε = S·σ with σ = σxx only. Every particle away from the grips (2 layers) and from the edges
  // of the free faces (1 site) must be free of force.
  const std::string grips =
      R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x"]},
          {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.001}}])";
  for (const double angle : {0.0, 90.0}) {
    CAPTURE(angle);
    const std::string plies =
        R"([{"material": "G", "angle": )" + std::to_string(angle) + R"(, "thickness": 5}])";
    double worst_free[2] = {0, 0};
    for (const bool on : {true, false}) {
      const auto m = test::model_from(
          test::with_surface_correction(test::block_scene(8, 6, plies, grips, kGeneric), on));
      const auto C = material::rotate_about_z(
          material::stiffness_matrix(m.scene.materials[0].constants), angle);
      const double sigma = 0.01;  // small: geometric nonlinearity O(ε) stays below the check
      Eigen::Matrix<double, 6, 1> s = Eigen::Matrix<double, 6, 1>::Zero();
      s[0] = sigma;
      const Eigen::Matrix<double, 6, 1> eps = C.inverse() * s;
      const double E[3][3] = {{eps[0], 0, 0}, {0, eps[1], 0}, {0, 0, eps[2]}};
      const auto u = homogeneous(m, E);
      const std::size_t n = m.particles.size();
      std::vector<double> sums(forces::kShellSumStride * n), f(3 * n);
      forces::internal_forces(m.view(), u.data(), sums.data(), f.data());
      for (std::size_t i = 0; i < n; ++i) {
        const int* site = &m.particles.site[3 * i];
        if (site[0] < 2 || site[0] > m.grid.nx - 3) continue;
        const bool near_y = site[1] <= 1 || site[1] >= m.grid.ny - 2;
        const bool near_z = site[2] <= 1 || site[2] >= m.grid.nz - 2;
        if (near_y && near_z) continue;  // next to an edge of the free faces
        for (int a = 0; a < 3; ++a)
          worst_free[on ? 0 : 1] = std::max(worst_free[on ? 0 : 1], std::abs(f[3 * i + a]));
      }
      worst_free[on ? 0 : 1] /= sigma;  // per unit of σ·(2R)²
    }
    INFO("largest force on a particle off the grips and edges, / (σ (2R)²), with / without: "
         << worst_free[0] << " / " << worst_free[1]);
    CHECK(worst_free[0] < 1e-6);
    CHECK(worst_free[1] > 1e-3);
  }
}
