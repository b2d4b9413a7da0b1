// The "mirror" free-face rule (lattice.surface_correction = "mirror", docs/surface_correction.md):
// a missing bond is replaced by a ghost, the mean of the opposite bond and of the mirror image
// across the face (the mirror alone at edges and corners where the opposite is missing). Checked
// here independently of how it is implemented: forces are the exact gradient of the energy and the
// tangent their derivative (finite differences, with the cross terms between a ghost's two
// partners); a block under a homogeneous strain that its faces admit (no shear through a face,
// ε_nt = 0) stores the continuum energy density in every particle, faces, edges and corners
// included; such a state is an equilibrium with traction-free faces.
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
// Isotropic with ν = 1/4: every T vanishes (Cauchy material), the kernels without pass 1.
const std::string kCauchy = R"({"G": { "E": 10000, "nu": 0.25 }})";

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

// The holed cross-ply block of the other force tests with the given rule and material.
app::Model holed(const std::string& rule, const std::string& materials) {
  std::string scene = test::holed_cross_ply_scene();
  if (materials != "IM7") {
    const auto at = scene.find(R"("materials": )");
    const auto end = scene.find(R"(, "laminate")");
    scene.replace(at, end - at, R"("materials": )" + materials);
    for (std::size_t p = scene.find(R"("material": "IM7")"); p != std::string::npos;
         p = scene.find(R"("material": "IM7")", p))
      scene.replace(p, 17, R"("material": "G")");
  }
  return test::model_from(test::with_face_rule(scene, rule));
}

}  // namespace

TEST_CASE("mirror rule: the ghost table holds cross couplings, and edge particles get ghosts") {
  const auto m = holed("\"mirror\"", "IM7");
  REQUIRE(!m.bonds.ghosts.empty());
  CHECK(m.bonds.weight.empty());
  const auto& g = m.bonds.ghosts;
  CHECK(g.num_slots() > 0);
  CHECK(g.cross_end.size() > 0);
  // Every cross coupling is symmetric and joins two bond ends of one particle and one shell.
  std::size_t asymmetric = 0, foreign = 0;
  for (std::size_t i = 0; i < m.particles.size(); ++i)
    for (std::uint32_t b = m.bonds.row_begin[i]; b < m.bonds.row_begin[i + 1]; ++b)
      forces::for_each_cross(g, g.slot[b], [&](std::uint32_t c, double x) {
        if (c < m.bonds.row_begin[i] || c >= m.bonds.row_begin[i + 1] ||
            bonds::shell_of(m.bonds.direction[c]) != bonds::shell_of(m.bonds.direction[b]))
          ++foreign;
        double back = 0;
        forces::for_each_cross(g, g.slot[c], [&](std::uint32_t d, double y) {
          if (d == b) back = y;
        });
        if (back != x) ++asymmetric;
      });
  CHECK(foreign == 0);
  CHECK(asymmetric == 0);
  // The corner particle (0, 0, 0) has one in-plane diagonal, (1, 1, 0), for the four of a bulk
  // particle: its twin (−1, −1, 0) is missing, and so are (1, −1, 0) and (−1, 1, 0), whose
  // opposites are missing too (the twin rule leaves them out) but whose mirror across the x or y
  // face is (1, 1, 0). Its ghosts make up all three: weights 4, no cross coupling (one partner).
  std::size_t corner = m.particles.size();
  for (std::size_t i = 0; i < m.particles.size(); ++i)
    if (m.particles.site[3 * i] == 0 && m.particles.site[3 * i + 1] == 0 &&
        m.particles.site[3 * i + 2] == 0)
      corner = i;
  REQUIRE(corner < m.particles.size());
  const int diagonal = bonds::direction_index(1, 1, 0);
  bool found = false;
  for (std::uint32_t b = m.bonds.row_begin[corner]; b < m.bonds.row_begin[corner + 1]; ++b) {
    if (m.bonds.direction[b] != diagonal) continue;
    found = true;
    CHECK(g.sum_weight[g.slot[b]] == 4.0);
    CHECK(g.local_weight[g.slot[b]] == 4.0);
    CHECK(g.cross_begin[g.slot[b] + 1] == g.cross_begin[g.slot[b]]);
  }
  CHECK(found);
  // An x− face particle in the middle of the face: its diagonal
  // (1, 1, 0) is the twin of the missing (−1, −1, 0) and the mirror of the missing (−1, 1, 0),
  // each with weight ½: sum weight 2, local weight 1.5, cross weight ½ with (1, −1, 0).
  for (std::size_t i = 0; i < m.particles.size(); ++i) {
    const int* site = &m.particles.site[3 * i];
    if (site[0] != 0 || site[1] != 1 || site[2] != 1) continue;
    for (std::uint32_t b = m.bonds.row_begin[i]; b < m.bonds.row_begin[i + 1]; ++b) {
      if (m.bonds.direction[b] != diagonal) continue;
      CHECK(g.sum_weight[g.slot[b]] == 2.0);
      CHECK(g.local_weight[g.slot[b]] == 1.5);
      int crosses = 0;
      forces::for_each_cross(g, g.slot[b], [&](std::uint32_t c, double x) {
        ++crosses;
        CHECK(m.bonds.direction[c] == bonds::direction_index(1, -1, 0));
        CHECK(x == 0.5);
      });
      CHECK(crosses == 1);
    }
  }
}

TEST_CASE(
    "mirror rule: forces are minus the gradient of the energy, the tangent their derivative "
    "(cross-ply with a hole, faces, edges, corners, broken bonds; nonlocal and Cauchy)") {
  for (const char* materials : {"IM7", "cauchy"}) {
    CAPTURE(materials);
    auto m = holed("\"mirror\"", std::string(materials) == "IM7" ? "IM7" : kCauchy);
    REQUIRE(!m.bonds.ghosts.empty());
    CHECK(m.constants.nonlocal == (std::string(materials) == "IM7"));
    const std::size_t n = m.particles.size();
    for (int pass = 0; pass < 2; ++pass) {
      CAPTURE(pass);
      if (pass == 1)  // break a spread of bonds (both ends): the ghost table stays as built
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
      for (std::size_t k = 0; k < 3 * n; k += 3) {
        auto up = u, um = u;
        up[k] += h;
        um[k] -= h;
        worst = std::max(worst, std::abs(-(energy_at(m, up) - energy_at(m, um)) / (2 * h) - f[k]));
      }
      MESSAGE(std::string(materials)
              << " pass " << pass << ": max |f + dE/du| / max |f| = " << worst / scale);
      CHECK(worst < 1e-6 * scale);
      // The general kernel (compute_internal_forces) agrees with the fused one.
      std::vector<double> f_general(3 * n);
      forces::compute_shell_sums(m.view(), u.data(), sums.data());
      forces::compute_internal_forces(m.view(), u.data(), sums.data(), f_general.data());
      double general = 0;
      for (std::size_t k = 0; k < 3 * n; ++k)
        general = std::max(general, std::abs(f_general[k] - f[k]));
      CHECK(general <= 1e-12 * scale);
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
      MESSAGE(std::string(materials)
              << " pass " << pass << ": max |K p - FD| / max |K p| = " << worst_t / scale_t);
      CHECK(worst_t < 1e-6 * scale_t);
    }
  }
}

TEST_CASE(
    "mirror rule: under a homogeneous strain its faces admit, every particle of a block (faces, "
    "edges, corners) stores the continuum energy density") {
  // A 0/90 stack of 3 + 3 layers on a 6 × 5 footprint: most particles are on a face, edge or
  // corner. Strains: (a) normal strains only, admissible at every face; (b) with a shear ε_xy,
  // admissible at the z faces only; (c) with ε_yz, admissible at the x faces only. A particle is
  // checked when the strain is admissible at every face it lies on.
  struct Case {
    double eps[6];        // Voigt: xx yy zz yz xz xy
    std::uint8_t exempt;  // faces (bit a: the two faces normal to axis a) where it is inadmissible
  };
  const Case cases[3] = {{{1.1e-6, -0.7e-6, 0.4e-6, 0, 0, 0}, 0},
                         {{1.1e-6, -0.7e-6, 0.4e-6, 0, 0, 0.6e-6}, 1 | 2},
                         {{1.1e-6, -0.7e-6, 0.4e-6, 0.9e-6, 0, 0}, 2 | 4}};
  const std::string plies =
      R"([{"material": "G", "angle": 0, "thickness": 3}, {"material": "G", "angle": 90, "thickness": 3}])";
  for (const char* closure : {"tensor", "cyclic"}) {
    CAPTURE(closure);
    std::string mats = kGeneric;
    mats.insert(mats.size() - 2, std::string(R"(, "closure": ")") + closure + "\"");
    for (int c = 0; c < 3; ++c) {
      CAPTURE(c);
      const double* eps = cases[c].eps;
      const double E[3][3] = {{eps[0], eps[5] / 2, eps[4] / 2},
                              {eps[5] / 2, eps[1], eps[3] / 2},
                              {eps[4] / 2, eps[3] / 2, eps[2]}};
      Eigen::Matrix<double, 6, 1> e;
      for (int k = 0; k < 6; ++k) e[k] = eps[k];
      double worst[2] = {0, 0}, worst_inadmissible = 0;
      std::size_t checked = 0, on_edges = 0;
      for (const char* rule : {"\"mirror\"", "\"off\""}) {
        const bool mirror = std::string(rule) == "\"mirror\"";
        const auto m = test::model_from(
            test::with_face_rule(test::block_scene(6, 5, plies, test::kMonitor, mats), rule));
        const auto u = homogeneous(m, E);
        const std::size_t n = m.particles.size();
        std::vector<double> sums(forces::kShellSumStride * n), energy(n);
        forces::compute_shell_sums(m.view(), u.data(), sums.data());
        forces::particle_energy(m.view(), u.data(), sums.data(), energy.data());
        const auto& spec = m.scene.materials[0];
        for (std::size_t i = 0; i < n; ++i) {
          const double angle = m.plies[m.particles.ply[i]].angle;
          const auto C =
              material::rotate_about_z(material::stiffness_matrix(spec.constants), angle);
          const double expected = 0.5 * e.dot(C * e) * m.particle_volume();
          const int n_axes[3] = {m.grid.nx, m.grid.ny, m.grid.nz};
          std::uint8_t faces = 0;
          for (int a = 0; a < 3; ++a) {
            const int k = m.particles.site[3 * i + a];
            if (k == 0 || k == n_axes[a] - 1) faces |= static_cast<std::uint8_t>(1 << a);
          }
          const double error = std::abs(energy[i] / expected - 1);
          if (faces & cases[c].exempt) {
            if (mirror) worst_inadmissible = std::max(worst_inadmissible, error);
            continue;
          }
          worst[mirror ? 0 : 1] = std::max(worst[mirror ? 0 : 1], error);
          if (mirror) {
            ++checked;
            on_edges += (faces & (faces - 1)) != 0;  // on two or three pairs of faces
          }
        }
      }
      INFO("particles checked "
           << checked << " (" << on_edges
           << " on edges or corners); worst relative energy error mirror / off: " << worst[0]
           << " / " << worst[1]
           << "; on faces where the strain is not admissible (mirror): " << worst_inadmissible);
      CHECK(worst[0] < 1e-5);  // geometric nonlinearity at ε ~ 1e-6
      CHECK(worst[1] > 1e-2);  // the plain lattice is soft at its faces
      if (c == 0) CHECK(on_edges > 0);
      if (c > 0) CHECK(worst_inadmissible > 1e-3);  // the rule is exact only where ε_nt = 0
    }
  }
}

TEST_CASE(
    "mirror rule: a uniaxial stress state is an equilibrium at traction-free faces, with the "
    "loaded faces held as grips; its edges are nearer one than under the twin rule or none") {
  // UD block 8 × 6 × 5 of the generic ply at 0° and at 90°, x faces prescribed in x (grips);
  // ε = S·σ with σ = σxx only. Every particle away from the grips (2 layers) and from the edges of
  // the free faces (1 site) must be free of force, as under the twin rule
  // (tests/forces/test_surface_correction.cpp). On an edge the energy is right (test above) but
  // the forces do not balance: the edge particle's one inward yz diagonal stands in for three
  // missing ones, with a tension the neighbours next to the edge feel too. Measured: the mirror
  // rule's edges are nearer equilibrium than the twin rule's, which are further than without a
  // rule (docs/surface_correction.md).
  const std::string grips =
      R"([{"name": "left", "region": {"face": "x-"}, "fix": ["x"]},
          {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.001}}])";
  for (const double angle : {0.0, 90.0}) {
    CAPTURE(angle);
    const std::string plies =
        R"([{"material": "G", "angle": )" + std::to_string(angle) + R"(, "thickness": 5}])";
    double worst_face[3] = {0, 0, 0}, worst_near[3] = {0, 0, 0}, worst_edge[3] = {0, 0, 0};
    const char* rules[3] = {"\"mirror\"", "\"twin\"", "\"off\""};
    for (int r = 0; r < 3; ++r) {
      const auto m = test::model_from(
          test::with_face_rule(test::block_scene(8, 6, plies, grips, kGeneric), rules[r]));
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
        const bool on_y = site[1] == 0 || site[1] == m.grid.ny - 1;
        const bool on_z = site[2] == 0 || site[2] == m.grid.nz - 1;
        const bool near_y = site[1] <= 1 || site[1] >= m.grid.ny - 2;
        const bool near_z = site[2] <= 1 || site[2] >= m.grid.nz - 2;
        for (int a = 0; a < 3; ++a) {
          const double force = std::abs(f[3 * i + a]) / sigma;  // per unit of σ·(2R)²
          double& worst = (on_y && on_z)       ? worst_edge[r]
                          : (near_y && near_z) ? worst_near[r]
                                               : worst_face[r];
          worst = std::max(worst, force);
        }
      }
    }
    MESSAGE("angle " << angle
                     << ": largest force / (σ (2R)²) on a particle off the grips and edges, mirror "
                        "/ twin / off: "
                     << worst_face[0] << " / " << worst_face[1] << " / " << worst_face[2]
                     << "; next to an edge: " << worst_near[0] << " / " << worst_near[1] << " / "
                     << worst_near[2] << "; on an edge: " << worst_edge[0] << " / " << worst_edge[1]
                     << " / " << worst_edge[2]);
    CHECK(worst_face[0] < 1e-6);
    CHECK(worst_face[2] > 1e-3);
    CHECK(worst_edge[0] < worst_edge[2]);
    CHECK(worst_edge[0] < worst_edge[1]);
  }
}
