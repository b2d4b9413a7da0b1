// Hard cases (issue 6): numerically difficult scenes, each asserting an outcome — a trustworthy
// answer (checked against an independent solution: CLT, isotropic elasticity, beam theory) or a
// clear stop (exit code, message, checkpoint). Most run the lpm-dr binary on small scenes built
// here; a few use the library where the CLI cannot reach (fragment masses, broken solver masses).
// Every scene is small (< 3 200 particles): the whole file runs in well under a minute. The scenes
// run the plain lattice (lattice.surface_correction "off"): the brackets below were measured on it,
// and a 2 × 2 bar is all edges, where the default free-face rule changes the stiffness by half.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../support/cli.hpp"
#include "../support/files.hpp"
#include "../support/scenes.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/core/error.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/material/orthotropic.hpp"
#include "lpm/material/spring_constants.hpp"
#include "lpm/output/checkpoint.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path scratch(const std::string& name) {
  return lpm::test::scratch_dir("hard", name);
}

using lpm::test::slurp;

using Run = lpm::test::CliRun;
using lpm::test::quote;
constexpr auto& run = lpm::test::run_cli;

/// Write `scene` as dir/name.json and run it (2 threads, output dir/name).
Run run_scene(const json& scene, const fs::path& dir, const std::string& name,
              const std::string& extra = "") {
  const auto config = dir / (name + ".json");
  std::ofstream(config) << scene.dump(1);
  return run(
      "--config " + quote(config) + " --output " + quote(dir / name) + " --threads 2 " + extra,
      dir);
}

using lpm::test::Columns;
using lpm::test::read_csv;

/// Every number in a JSON document is finite (nlohmann writes NaN/Inf as null: none allowed
/// either).
void check_finite(const json& j, const std::string& where) {
  if (j.is_object() || j.is_array()) {
    for (auto it = j.begin(); it != j.end(); ++it) check_finite(*it, where);
    return;
  }
  INFO(where);
  CHECK_FALSE(j.is_null());
  if (j.is_number()) CHECK(std::isfinite(j.get<double>()));
}

double error_pct(double value, double exact) {
  return 100.0 * (value / exact - 1.0);
}

// ---------------------------------------------------------------------------------------------
// Materials (mm-N-MPa).

/// The extreme-contrast carbon/epoxy: k3 ≈ 0.4 % of k1.
json contrast_material() {
  return {{"E1", 171400}, {"E2", 9080},   {"E3", 9080},   {"G12", 5290}, {"G13", 5290},
          {"G23", 2990},  {"nu12", 0.32}, {"nu13", 0.32}, {"nu23", 0.52}};
}

json im7_material() {
  return {{"E1", 171420}, {"E2", 9080},   {"E3", 9080},   {"G12", 5290}, {"G13", 5290},
          {"G23", 3500},  {"nu12", 0.32}, {"nu13", 0.32}, {"nu23", 0.30}};
}

lpm::material::EngineeringConstants constants_of(const json& m) {
  lpm::material::EngineeringConstants c;
  c.E1 = m["E1"];
  c.E2 = m["E2"];
  c.E3 = m["E3"];
  c.G12 = m["G12"];
  c.G13 = m["G13"];
  c.G23 = m["G23"];
  c.nu12 = m["nu12"];
  c.nu13 = m["nu13"];
  c.nu23 = m["nu23"];
  return c;
}

/// Classical lamination theory, independent of the engine: in-plane modulus Ex of a free
/// symmetric laminate of equal-thickness 0°/90° plies, Ex = (A11 A22 − A12²)/(A22 h).
double clt_modulus_x(const json& m, const std::vector<int>& angles) {
  const double E1 = m["E1"], E2 = m["E2"], G12 = m["G12"], nu12 = m["nu12"];
  const double nu21 = nu12 * E2 / E1, d = 1 - nu12 * nu21;
  const double Q11 = E1 / d, Q22 = E2 / d, Q12 = nu12 * E2 / d;
  (void)G12;  // no shear coupling for 0°/90° plies loaded along x
  double A11 = 0, A22 = 0, A12 = 0;
  for (int a : angles) {
    A11 += a == 0 ? Q11 : Q22;
    A22 += a == 0 ? Q22 : Q11;
    A12 += Q12;
  }
  return (A11 * A22 - A12 * A12) / A22 /
         static_cast<double>(angles.size());  // per unit ply thickness
}

/// Lattice coordinate of the particle layer nearest to x (centres at (i + ½)·2R).
double layer_centre(double x, double R) {
  return (std::round(x / (2 * R) - 0.5) + 0.5) * 2 * R;
}

/// A tension coupon L × W of plies `angles`, `layers` particle layers each, both ends clamped
/// (y, z fixed), the right end pulled by 0.1 % of L; two monitor layers at L/4 and 3L/4 give the
/// gauge strain away from the clamps.
json coupon(const json& material, const std::vector<int>& angles, int layers, double R, double L,
            double W, const std::string& method = "adr") {
  json plies = json::array();
  for (int a : angles)
    plies.push_back({{"material", "ply"}, {"angle", a}, {"thickness", layers * 2 * R}});
  const double a = layer_centre(L / 4, R), b = layer_centre(3 * L / 4, R);
  return {
      {"title", "coupon"},
      {"units", "mm-N-MPa"},
      {"lattice", {{"radius", R}, {"surface_correction", "off"}}},
      {"materials", {{"ply", material}}},
      {"laminate", {{"plies", plies}}},
      {"specimen", {{"length", L}, {"width", W}}},
      {"boundary",
       {{{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x", "y", "z"}}},
        {{"name", "right"},
         {"region", {{"face", "x+"}}},
         {"displacement", {{"x", 0.001 * L}}},
         {"fix", {"y", "z"}}},
        {{"name", "m1"}, {"region", {{"box", {{a - R / 2, -1e6, -1e6}, {a + R / 2, 1e6, 1e6}}}}}},
        {{"name", "m2"}, {"region", {{"box", {{b - R / 2, -1e6, -1e6}, {b + R / 2, 1e6, 1e6}}}}}}}},
      {"solver", {{"method", method}}},
      {"output", {{"vtk_every", 0}, {"checkpoint_every", 0}}}};
}

struct CouponResult {
  double modulus = 0;
  double iterations = 0;
  double residual = 0;
  std::string err;  // stderr of the run (warnings, progress)
};

/// Run a coupon() scene; gauge modulus = (F / area) / ((u_m2 − u_m1) / gauge length).
CouponResult run_coupon(const json& scene, const fs::path& dir, const std::string& name) {
  const auto r = run_scene(scene, dir, name);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto h = read_csv(dir / name / "history.csv");
  const double R = scene["lattice"]["radius"];
  const auto& box1 = scene["boundary"][2]["region"]["box"];
  const auto& box2 = scene["boundary"][3]["region"]["box"];
  const double gauge = box2[0][0].get<double>() - box1[0][0].get<double>();
  const double thickness =
      2 * R * static_cast<double>(scene["laminate"]["plies"].size()) *
      std::round(scene["laminate"]["plies"][0]["thickness"].get<double>() / (2 * R));
  const double area = scene["specimen"]["width"].get<double>() * thickness;
  const double eps = (h.at("m2_ux").back() - h.at("m1_ux").back()) / gauge;
  return {h.at("right_fx").back() / area / eps, h.at("iterations").back(), h.at("residual").back(),
          r.err};
}

/// A bar of an isotropic, Cauchy (ν = 0.25: every T = 0) material that fails at 1 % stretch.
json failing_bar(int nx, int n, const json& boundary, int increments) {
  return {
      {"title", "bar"},
      {"units", "mm-N-MPa"},
      {"lattice", {{"radius", 0.5}, {"surface_correction", "off"}}},
      {"materials",
       {{"m",
         {{"E", 1000},
          {"nu", 0.25},
          {"failure",
           {{"criterion", "stretch"}, {"fibre", 0.01}, {"transverse", 0.01}, {"shear", 0.02}}}}}}},
      {"laminate", {{"plies", {{{"material", "m"}, {"thickness", n}}}}}},
      {"specimen", {{"length", nx}, {"width", n}}},
      {"boundary", boundary},
      {"loading", {{"increments", increments}}},
      {"failure", json::object()},
      {"output", {{"vtk_every", 0}, {"checkpoint_every", 0}}}};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
TEST_CASE(
    "hard 1: extreme contrast (k3 < 0.5 % of k1) converges and the coupon modulus matches CLT") {
  const auto dir = scratch("contrast");
  const json mat = contrast_material();
  const double R = 0.03125;  // 2 layers per ply, 4 plies: 0.5 mm thick
  // The engine's own spring constants: the transverse axial spring is tiny next to the fibre one.
  {
    const auto model = lpm::test::model_from(coupon(mat, {0, 90, 90, 0}, 2, R, 3.0625, 0.5).dump());
    const auto& k = model.plies[0].springs.k;
    MESSAGE("k1 = " << k[0] << ", k3 = " << k[1] << ", k3/k1 = " << 100 * k[1] / k[0] << " %");
    CHECK(k[1] > 0);
    CHECK(k[1] < 0.005 * k[0]);
    CHECK(k[2] == doctest::Approx(k[1]));  // transversely isotropic: k5 = k3
  }
  // Tolerances are measured: the lattice's free surfaces are softer than the continuum, by
  // −1.44 % ([0/90]s) and −0.49 % ([0]4) on this 8-particle-wide strip
  // (tests/app/test_verification.cpp finds −0.81 % for a 40-particle-wide [0/90]s coupon; the error
  // falls with the width).
  struct Case {
    const char* name;
    std::vector<int> angles;
    const char* method;
    double lo, hi;
  };
  const Case cases[] = {{"crossply_adr", {0, 90, 90, 0}, "adr", -2.0, -0.9},
                        {"crossply_newton", {0, 90, 90, 0}, "newton-pcg", -2.0, -0.9},
                        {"ud_adr", {0, 0, 0, 0}, "adr", -1.0, -0.1}};
  for (const auto& c : cases) {
    const auto result = run_coupon(coupon(mat, c.angles, 2, R, 3.0625, 0.5, c.method), dir, c.name);
    const double exact = clt_modulus_x(mat, c.angles);
    const double err = error_pct(result.modulus, exact);
    MESSAGE(std::string(c.name) << ": E = " << result.modulus << " MPa, CLT " << exact
                                << " MPa, error " << err << " %, " << result.iterations
                                << " iterations, residual " << result.residual);
    CHECK(result.residual <= 1e-6);
    CHECK(err > c.lo);
    CHECK(err < c.hi);
    CHECK(result.iterations < 5000);  // measured 420 (ADR) and 483 (Newton-PCG) for the cross-ply
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
namespace {
/// IM7-like ply whose C22 − C23 − G12 = margin · G12 (docs/theory.md §4: k3 = k5 = 4R(C22 − C23 −
/// G12)). For a transversely isotropic ply C22 − C23 = E2/(1 + ν23), so ν23 = E2/((1 + margin) G12)
/// − 1; G23 is the consistent E2/(2(1 + ν23)).
json near_limit_material(double margin) {
  json m = im7_material();
  const double E2 = m["E2"], G12 = m["G12"];
  const double nu23 = E2 / ((1 + margin) * G12) - 1;
  m["nu23"] = nu23;
  m["G23"] = E2 / (2 * (1 + nu23));
  return m;
}
}  // namespace

TEST_CASE(
    "hard 2: near the stability limit, +1 % runs and converges, -1 % is refused with exit 2") {
  const auto dir = scratch("limit");
  for (double margin : {0.01, -0.01}) {
    const json mat = near_limit_material(margin);
    const auto C = lpm::material::stiffness_matrix(constants_of(mat));
    const double G12 = mat["G12"];
    CHECK((C(1, 1) - C(1, 2) - G12) / G12 == doctest::Approx(margin).epsilon(1e-9));
  }
  const double R = 0.0625;
  // +1 %: k3 is 0.03 % of k1. A smooth load (tension) and a point load, which excites the
  // short-wave modes that become soft near the limit, both converge.
  {
    const json mat = near_limit_material(0.01);
    const auto model = lpm::test::model_from(coupon(mat, {0, 90, 90, 0}, 1, R, 2.125, 0.5).dump());
    const auto& k = model.plies[0].springs.k;
    MESSAGE("+1 %: k3/k1 = " << k[1] / k[0] << ", margin "
                             << lpm::material::stability_margin(model.plies[0].springs));
    CHECK(k[1] > 0);
    CHECK(k[1] < 5e-4 * k[0]);
    // The in-plane modulus does not depend on nu23/G23 (CLT): the near-critical ply gives the
    // same coupon modulus as the standard IM7 ply, to the lattice error of hard 1.
    const auto near =
        run_coupon(coupon(mat, {0, 90, 90, 0}, 2, R, 3.125, 1.0), dir, "near_tension");
    const auto standard =
        run_coupon(coupon(im7_material(), {0, 90, 90, 0}, 2, R, 3.125, 1.0), dir, "im7_tension");
    const double exact = clt_modulus_x(mat, {0, 90, 90, 0});
    MESSAGE("+1 %: E = " << near.modulus << " (" << error_pct(near.modulus, exact) << " % vs CLT), "
                         << near.iterations << " iterations; IM7 E = " << standard.modulus << ", "
                         << standard.iterations << " iterations");
    // Measured: −2.62 % (near limit) and −1.89 % (IM7) against CLT on this 16-particle-wide
    // coupon: the free-surface softening depends a little on the transverse constants.
    CHECK(near.residual <= 1e-6);
    CHECK(error_pct(near.modulus, exact) > -3.2);
    CHECK(error_pct(near.modulus, exact) < -2.0);
    CHECK(std::abs(error_pct(near.modulus, standard.modulus)) < 1.2);

    json poke = coupon(mat, {0, 90, 90, 0}, 2, R, 2.125, 0.5);
    poke["boundary"] = {{{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x", "y", "z"}}},
                        {{"name", "right"}, {"region", {{"face", "x+"}}}, {"fix", {"x", "y", "z"}}},
                        {{"name", "poke"},
                         {"region", {{"box", {{1.0, 0.25, 0.9}, {1.125, 0.375, 1.0}}}}},
                         {"force", {{"z", -1.0}, {"y", 0.5}}}}};
    const auto r = run_scene(poke, dir, "near_point_load", "--quiet");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto h = read_csv(dir / "near_point_load" / "history.csv");
    MESSAGE("+1 %, point load: " << h.at("iterations").back() << " iterations");
    CHECK(h.at("residual").back() <= 1e-6);
    CHECK(h.at("poke_uz").back() < 0);
  }
  // −1 %: refused before anything runs, naming the constant and the condition.
  {
    const json scene = coupon(near_limit_material(-0.01), {0, 90, 90, 0}, 1, R, 2.125, 0.5);
    CHECK_THROWS_AS(lpm::test::model_from(scene.dump()), lpm::InputError);
    for (const char* extra : {"--quiet", "--validate"}) {
      const auto r = run_scene(scene, dir, "below_limit", extra);
      INFO(r.err);
      CHECK(r.exit_code == 2);
      CHECK(r.err.find("materials.\"ply\"") != std::string::npos);
      CHECK(r.err.find("k3 = -") != std::string::npos);
      CHECK(r.err.find("G23 > G12/2") != std::string::npos);
    }
    CHECK_FALSE(fs::exists(dir / "below_limit" / "history.csv"));
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE(
    "hard 3: one particle layer per ply runs, warns that accuracy needs 4 layers, and stays sane") {
  const auto dir = scratch("thin");
  const double R = 0.0625;
  const json mat = contrast_material();
  auto check_warnings = [](const std::string& err, int plies) {
    for (int p = 0; p < plies; ++p) {
      const std::string w =
          "warning: laminate.plies[" + std::to_string(p) + "].thickness: only 1 particle layer(s)";
      CHECK(err.find(w) != std::string::npos);
    }
    CHECK(err.find(">= 4 layers per ply") != std::string::npos);
  };
  // [0/90]s in tension: the membrane modulus is still close to CLT (measured −1.58 %).
  {
    const auto result = run_coupon(coupon(mat, {0, 90, 90, 0}, 1, R, 4.125, 1.0), dir, "tension");
    check_warnings(result.err, 4);
    const double err = error_pct(result.modulus, clt_modulus_x(mat, {0, 90, 90, 0}));
    MESSAGE("1 layer/ply tension: error vs CLT " << err << " %, " << result.iterations
                                                 << " iterations");
    CHECK(err > -2.5);
    CHECK(err < -0.5);
  }
  // [0/90]s cantilever (4 mm, 0.5 mm thick) with a tip load: bending with one layer per ply.
  // Against Timoshenko beam theory with the CLT bending stiffness 1/d11 (narrow beam) and the
  // ply-averaged transverse shear modulus; measured +8.9 % (coarse through the thickness and the
  // clamp is not rigid-rotation free), so 15 % is the sanity bound.
  {
    json scene = coupon(mat, {0, 90, 90, 0}, 1, R, 4.0, 0.5);
    scene["boundary"] = {{{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x", "y", "z"}}},
                         {{"name", "tip"}, {"region", {{"face", "x+"}}}, {"force", {{"z", -0.1}}}}};
    const auto r = run_scene(scene, dir, "cantilever");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    check_warnings(r.err, 4);
    const auto h = read_csv(dir / "cantilever" / "history.csv");
    CHECK(h.at("residual").back() <= 1e-6);
    const double t = 2 * R, hh = 4 * t, b = 0.5, span = 4.0 - 2 * R;  // clamp layer to load layer
    const double E1 = mat["E1"], E2 = mat["E2"], nu12 = mat["nu12"], G13 = mat["G13"],
                 G23 = mat["G23"];
    const double d = 1 - nu12 * nu12 * E2 / E1, Q11 = E1 / d, Q22 = E2 / d, Q12 = nu12 * E2 / d;
    auto z3 = [](double z0, double z1) { return (z1 * z1 * z1 - z0 * z0 * z0) / 3; };
    const double outer = 2 * z3(hh / 2 - t, hh / 2), inner = 2 * z3(0, hh / 2 - t);
    const double D11 = Q11 * outer + Q22 * inner, D22 = Q22 * outer + Q11 * inner,
                 D12 = Q12 * (outer + inner);
    const double bending = b * (D11 - D12 * D12 / D22);
    const double shear = 5.0 / 6.0 * 0.5 * (G13 + G23) * b * hh;
    const double exact = -0.1 * (span * span * span / (3 * bending) + span / shear);
    const double err = error_pct(h.at("tip_uz").back(), exact);
    MESSAGE("1 layer/ply cantilever: tip " << h.at("tip_uz").back() << " vs Timoshenko " << exact
                                           << " (" << err << " %), " << h.at("iterations").back()
                                           << " iterations");
    CHECK(std::abs(err) < 15);
  }
  // A laminate that is a single particle layer (one ply of one layer): in-plane tension runs.
  {
    json scene = coupon(mat, {0}, 1, R, 2.0, 0.5);
    scene["boundary"] = {
        {{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x", "y", "z"}}},
        {{"name", "right"}, {"region", {{"face", "x+"}}}, {"displacement", {{"x", 0.002}}}}};
    const auto r = run_scene(scene, dir, "sheet");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    check_warnings(r.err, 1);
    const auto h = read_csv(dir / "sheet" / "history.csv");
    CHECK(h.at("residual").back() <= 1e-6);
    CHECK(h.at("right_fx").back() > 0);
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
namespace {
/// An n³ isotropic block (R = 0.5), compressed along x by 0.1 %: x- and x+ faces rollers in x,
/// y-/z- faces rollers; `confined` also fixes the normal component on the y+ and z+ faces
/// (uniaxial strain), otherwise those faces are free (uniaxial stress). Profiles: the mid plane.
json block(int n, double nu, bool confined) {
  json b = {
      {{"name", "xm"}, {"region", {{"face", "x-"}}}, {"fix", {"x"}}},
      {{"name", "xp"}, {"region", {{"face", "x+"}}}, {"displacement", {{"x", -0.001 * (n - 1)}}}},
      {{"name", "ym"}, {"region", {{"face", "y-"}}}, {"fix", {"y"}}},
      {{"name", "zm"}, {"region", {{"face", "z-"}}}, {"fix", {"z"}}}};
  if (confined) {
    b.push_back({{"name", "yp"}, {"region", {{"face", "y+"}}}, {"fix", {"y"}}});
    b.push_back({{"name", "zp"}, {"region", {{"face", "z+"}}}, {"fix", {"z"}}});
  } else {
    b.push_back({{"name", "yp"}, {"region", {{"face", "y+"}}}});
  }
  return {{"title", "block"},
          {"units", "mm-N-MPa"},
          {"lattice", {{"radius", 0.5}, {"surface_correction", "off"}}},
          {"materials", {{"m", {{"E", 1000}, {"nu", nu}}}}},
          {"laminate", {{"plies", {{{"material", "m"}, {"thickness", n}}}}}},
          {"specimen", {{"length", n}, {"width", n}}},
          {"boundary", b},
          {"output",
           {{"vtk_every", 0},
            {"checkpoint_every", 0},
            {"profiles", {{{"name", "mid"}, {"plane", {{"normal", "x"}, {"at", n / 2 + 0.5}}}}}}}}};
}
}  // namespace

TEST_CASE(
    "hard 4: isotropic nu = 0.49 is accepted and converges, checked against exact elasticity") {
  // Finding: the engine accepts nu = 0.49 (nonlocal T = 2.7 k) and ADR converges quickly. The
  // answer carries a boundary layer that decays as 2R/L: in uniaxial strain (σxx = C11 ε,
  // C11 = 17.1 E) the interior stress is −18.0 % (n = 8) and −9.1 % (n = 16) off, i.e.
  // −146 %·(2R/L), and the Richardson extrapolation 2e16 − e8 is within 1 % of exact.
  const auto dir = scratch("nu049");
  const double E = 1000, nu = 0.49, eps = -0.001;
  const double C11 = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
  double interior_err[2] = {0, 0};
  const int sizes[2] = {8, 16};
  for (int s = 0; s < 2; ++s) {
    const int n = sizes[s];
    const std::string name = "confined" + std::to_string(n);
    const auto r = run_scene(block(n, nu, true), dir, name, "--quiet");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto h = read_csv(dir / name / "history.csv");
    CHECK(h.at("residual").back() <= 1e-6);
    const auto p = read_csv(dir / name / "profiles" / "mid.csv");
    double sum = 0;
    int count = 0;
    for (std::size_t i = 0; i < p.at("sxx").size(); ++i) {
      const double y = p.at("y")[i], z = p.at("z")[i];
      if (y < 2 || y > n - 2 || z < 2 || z > n - 2) continue;  // ≥ 2 layers from every face
      sum += p.at("sxx")[i];
      ++count;
    }
    REQUIRE(count > 0);
    interior_err[s] = error_pct(sum / count, C11 * eps);
    MESSAGE("uniaxial strain n = " << n << ": interior sxx " << sum / count << " vs C11 eps "
                                   << C11 * eps << " (" << interior_err[s] << " %), "
                                   << h.at("iterations").back() << " iterations");
  }
  CHECK(interior_err[0] > -20.0);
  CHECK(interior_err[0] < -16.0);
  CHECK(interior_err[1] > -10.5);
  CHECK(interior_err[1] < -8.0);
  CHECK(std::abs(2 * interior_err[1] - interior_err[0]) <
        1.0);  // first order in 2R/L towards exact

  // Uniaxial stress (lateral faces free): E and nu from the reaction and the free-face motion.
  // Measured +4.6 % (E) and 0.481 (nu) at n = 8: near incompressibility the lattice is slightly
  // too stiff (at nu = 0.499 already +34 %; the engine does not warn).
  {
    const int n = 8;
    const auto r = run_scene(block(n, nu, false), dir, "free8", "--quiet");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto h = read_csv(dir / "free8" / "history.csv");
    CHECK(h.at("residual").back() <= 1e-6);
    const double E_eff = h.at("xp_fx").back() / (n * n) / eps;
    const double nu_eff = h.at("yp_uy").back() / (n - 1) / -eps;
    MESSAGE("uniaxial stress n = 8: E " << E_eff << " (" << error_pct(E_eff, E) << " %), nu "
                                        << nu_eff << ", " << h.at("iterations").back()
                                        << " iterations");
    CHECK(std::abs(error_pct(E_eff, E)) < 6.0);
    CHECK(nu_eff == doctest::Approx(nu).epsilon(0.03));
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
namespace {
json clamped_bar_boundary(const json& right_load) {
  json right = {{"name", "right"}, {"region", {{"face", "x+"}}}};
  for (auto it = right_load.begin(); it != right_load.end(); ++it) right[it.key()] = it.value();
  return {{{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x", "y", "z"}}}, right};
}
}  // namespace

TEST_CASE(
    "hard 5: one increment ten times the failure strain is cut back automatically and completes") {
  const auto dir = scratch("bigstep");
  // 12 × 2 × 2 bar, clamped; the bar fails at ~1.1 % nominal strain, the single increment asks 10
  // %.
  const json scene = failing_bar(
      12, 2, clamped_bar_boundary({{"displacement", {{"x", 1.1}}}, {"fix", {"y", "z"}}}), 1);
  const auto r = run_scene(scene, dir, "run");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto h = read_csv(dir / "run" / "history.csv");
  const auto& lf = h.at("load_factor");
  const auto& broken = h.at("broken_bonds");
  MESSAGE("load factors of the " << lf.size() << " rows: " << [&] {
    std::ostringstream s;
    for (double x : lf) s << x << " ";
    return s.str();
  }());
  // Cut back: the first accepted state is a small fraction of the increment, every load factor is
  // a sub-step of the bisection (a multiple of min_increment_fraction = 1/64), never decreasing,
  // and the last is the full load.
  CHECK(lf.front() <= 1.0 / 16);
  for (std::size_t i = 0; i < lf.size(); ++i) {
    CHECK(std::abs(lf[i] * 64 - std::round(lf[i] * 64)) < 1e-9);
    if (i > 0) CHECK(lf[i] >= lf[i - 1]);
  }
  CHECK(lf.back() == doctest::Approx(1.0));
  CHECK(r.err.find("load 0.0625") != std::string::npos);  // the progress line of the cut sub-step
  // The onset of breaking is bracketed to within the smallest sub-step.
  std::size_t first = 0;
  while (first < broken.size() && broken[first] == 0) ++first;
  REQUIRE(first > 0);
  REQUIRE(first < broken.size());
  CHECK(lf[first] - lf[first - 1] <= 1.0 / 64 + 1e-12);
  // The bar is broken through (no load left) and the run completed.
  const double peak = *std::max_element(h.at("right_fx").begin(), h.at("right_fx").end());
  CHECK(std::abs(h.at("right_fx").back()) < 1e-6 * peak);
  // Rows inside the cascade are relaxed to the cascade tolerance (100 × 1e-6); every step ends at
  // 1e-6 (the history's last row may be the post-separation stop).
  const auto& residual = h.at("residual");
  const auto& load = h.at("load_factor");
  for (std::size_t i = 0; i < residual.size(); ++i) {
    CHECK(residual[i] <= 1e-4);
    if (i + 1 < residual.size() && load[i + 1] != load[i]) CHECK(residual[i] <= 1e-6);
  }
  const auto summary = json::parse(slurp(dir / "run" / "summary.json"));
  check_finite(summary, "summary.json");
  CHECK(summary["completed"] == true);
  CHECK(summary["rows"] == lf.size());
  const auto& its = h.at("iterations");
  MESSAGE("iterations: " << summary["total_iterations"] << " in all, at most "
                         << *std::max_element(its.begin(), its.end()) << " in one row");
  CHECK(summary["peak_load"].get<double>() == doctest::Approx(peak));
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("hard 6: avalanche, a uniform bar whose bonds all reach the threshold at one load") {
  const auto dir = scratch("avalanche");
  // 12 × 4 × 4 bar on rollers (x- fixes x, y- fixes y, z- fixes z), pulled along x: a uniform
  // uniaxial stress, no scatter, so every axial bond reaches its critical stretch at (nearly)
  // the same load. Expected: one complete section (4 × 4 axial bonds and their diagonals) breaks
  // in a cascade at that single load; nothing else breaks; the load drops to zero.
  json boundary = {
      {{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x"}}},
      {{"name", "right"}, {"region", {{"face", "x+"}}}, {"displacement", {{"x", 0.22}}}},
      {{"name", "ym"}, {"region", {{"face", "y-"}}}, {"fix", {"y"}}},
      {{"name", "zm"}, {"region", {{"face", "z-"}}}, {"fix", {"z"}}}};
  const auto r = run_scene(failing_bar(12, 4, boundary, 10), dir, "run", "--quiet");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto h = read_csv(dir / "run" / "history.csv");
  const auto& in_row = h.at("bonds_broken_in_row");
  std::vector<std::size_t> breaking;
  for (std::size_t i = 0; i < in_row.size(); ++i)
    if (in_row[i] > 0) breaking.push_back(i);
  REQUIRE(!breaking.empty());
  const double cascade_load = h.at("load_factor")[breaking.front()];
  const std::size_t last = breaking.back();
  double most = 0;
  int elsewhere = 0;  // breaking rows at another load
  for (auto i : breaking) {
    if (h.at("load_factor")[i] != cascade_load) ++elsewhere;
    most = std::max(most, in_row[i]);
  }
  MESSAGE("cascade: " << breaking.size() << " rows at load factor " << cascade_load << " ("
                      << elsewhere << " breaking rows elsewhere), up to " << most
                      << " bonds in one row, " << h.at("broken_bonds").back() << " bonds ("
                      << h.at("broken_fibre").back() << " axial) in all");
  CHECK(elsewhere == 0);  // everything breaks at the one load, in one increment
  // At least the 4 × 4 axial bonds of one section break, and the damage stays localised
  // (measured with the cleave rule committed in 3e8ba93: exactly one section, 16 axial bonds + the
  // 48 diagonals of its crack face, in 10 rows of 5-10 bonds).
  CHECK(h.at("broken_fibre")[last] >= 16);
  CHECK(h.at("broken_fibre").back() <= 32);
  // The bar is separated by the cascade: no load left, then or at the end.
  const double peak = *std::max_element(h.at("right_fx").begin(), h.at("right_fx").end());
  CHECK(std::abs(h.at("right_fx")[last]) < 1e-3 * peak);
  CHECK(std::abs(h.at("right_fx").back()) < 1e-3 * peak);
  // Rows inside the cascade are relaxed to the cascade tolerance (100 × 1e-6); every step ends at
  // 1e-6 (the history's last row may be the post-separation stop).
  const auto& residual = h.at("residual");
  const auto& load = h.at("load_factor");
  for (std::size_t i = 0; i < residual.size(); ++i) {
    CHECK(residual[i] <= 1e-4);
    if (i + 1 < residual.size() && load[i + 1] != load[i]) CHECK(residual[i] <= 1e-6);
  }
  // The section breaks at the critical stretch: nominal strain at the peak ≈ 1 %.
  const double strain = 0.22 * cascade_load / 11;
  CHECK(strain > 0.009);
  CHECK(strain < 0.0105);
  const auto summary = json::parse(slurp(dir / "run" / "summary.json"));
  check_finite(summary, "summary.json");
  MESSAGE("iterations: " << summary["total_iterations"] << " in all");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE(
    "hard 7: a piece that detaches under force control is frozen: no NaN, residual without it, "
    "completes") {
  // 12 × 2 × 2 bar clamped at x-, pulled by a force on x+ beyond its strength: once a section
  // breaks, the loaded end is a loose fragment carrying the applied force. It must be frozen
  // (zero mass, out of the residual), neither accelerate (NaN, no convergence) nor drift, nor
  // keep breaking by itself.
  const json scene = failing_bar(12, 2, clamped_bar_boundary({{"force", {{"x", 60}}}}), 10);
  // CLI: outputs.
  const auto dir = scratch("fragments");
  const auto r = run_scene(scene, dir, "run", "--quiet");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto h = read_csv(dir / "run" / "history.csv");  // every value finite
  const auto summary = json::parse(slurp(dir / "run" / "summary.json"));
  check_finite(summary, "summary.json");
  CHECK(summary["completed"] == true);
  MESSAGE("iterations: " << summary["total_iterations"] << " in all");
  const auto& broken = h.at("broken_bonds");
  std::size_t first = 0;
  while (first < broken.size() && broken[first] == 0) ++first;
  REQUIRE(first < broken.size());
  MESSAGE("first break at row " << first << ", load factor " << h.at("load_factor")[first]
                                << "; bonds broken in all " << broken.back() << " (fibre "
                                << h.at("broken_fibre").back() << ")");
  // Rows inside the cascade are relaxed to the cascade tolerance (100 × 1e-6); every step ends at
  // 1e-6 (the history's last row may be the post-separation stop).
  const auto& residual = h.at("residual");
  const auto& load = h.at("load_factor");
  for (std::size_t i = 0; i < residual.size(); ++i) {
    CHECK(residual[i] <= 1e-4);
    if (i + 1 < residual.size() && load[i + 1] != load[i]) CHECK(residual[i] <= 1e-6);
  }
  // After the break the support carries nothing: the force acts on the frozen fragment only.
  for (std::size_t i = first; i < broken.size(); ++i) CHECK(std::abs(h.at("left_fx")[i]) < 1e-4);
  // One section breaks (2 × 2 axial bonds and the 8 diagonals of its crack face); the frozen
  // fragment does not go on breaking in its frozen-in stretched state.
  CHECK(h.at("broken_fibre").back() == 4);
  CHECK(broken.back() == 12);
  // Frozen means frozen: the fragment (and the loaded group on it) does not move any more, and
  // the applied force on it does no further work.
  for (std::size_t i = first; i < broken.size(); ++i) {
    CHECK(h.at("right_ux")[i] == doctest::Approx(h.at("right_ux")[first]).epsilon(1e-12));
    CHECK(h.at("external_work")[i] == doctest::Approx(h.at("external_work")[first]).epsilon(1e-12));
    CHECK(h.at("strain_energy")[i] <= h.at("strain_energy")[first] * (1 + 1e-12));
  }
  fs::remove_all(dir);

  // Library: the detached particles are exactly the fragment and have zero mass.
  auto model = lpm::test::model_from(scene.dump());
  lpm::app::RunOptions options;
  options.output_directory = scratch("fragments_lib");
  options.quiet = true;
  lpm::app::Simulation sim(model, options);
  sim.run();
  const auto detached =
      lpm::failure::detached_particles(model.bonds, model.boundary, model.particles.size());
  std::size_t loose = 0;
  for (std::size_t i = 0; i < detached.size(); ++i) {
    if (!detached[i]) continue;
    ++loose;
    for (int a = 0; a < 3; ++a) CHECK(sim.solver().masses()[3 * i + a] == 0.0);
    for (int a = 0; a < 3; ++a) CHECK(std::isfinite(sim.displacement()[3 * i + a]));
  }
  MESSAGE(loose << " of " << model.particles.size() << " particles detached");
  CHECK(loose > 0);
  CHECK(loose < model.particles.size());
  fs::remove_all(options.output_directory);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE(
    "hard 8: divergence (non-finite forces) exits 1 naming the increment, the last good state "
    "checkpointed") {
  // A legitimate scene that reaches a singular configuration: a 6-particle bar between a fixed
  // 'stop' layer (x = 4.5, x fixed) and the x+ layer, which is pushed by −2 in 4 increments. At
  // increment 2 the x+ layer lands on the stop layer: bonds of zero length, forces 0/0 = NaN at
  // the first force evaluation of that increment.
  const auto dir = scratch("diverge");
  json scene = {{"title", "crush"},
                {"units", "mm-N-MPa"},
                {"lattice", {{"radius", 0.5}, {"surface_correction", "off"}}},
                {"materials", {{"m", {{"E", 1000}, {"nu", 0.25}}}}},
                {"laminate", {{"plies", {{{"material", "m"}, {"thickness", 2}}}}}},
                {"specimen", {{"length", 6}, {"width", 2}}},
                {"boundary",
                 {{{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x", "y", "z"}}},
                  {{"name", "stop"},
                   {"region", {{"box", {{4.4, -1, -1}, {4.6, 9, 9}}}}},
                   {"fix", {"x", "y", "z"}}},
                  {{"name", "right"},
                   {"region", {{"face", "x+"}}},
                   {"displacement", {{"x", -2}}},
                   {"fix", {"y", "z"}}}}},
                {"loading", {{"increments", 4}}},
                {"output", {{"vtk_every", 0}, {"checkpoint_every", 0}}}};
  const auto config = dir / "crush.json";
  std::ofstream(config) << scene.dump(1);
  const auto out = dir / "run";
  const auto r = run("--config " + quote(config) + " --output " + quote(out) + " --threads 2", dir);
  INFO(r.err);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("run failed") != std::string::npos);
  CHECK(r.err.find("diverged") != std::string::npos);
  CHECK(r.err.find("non-finite") != std::string::npos);
  CHECK(r.err.find("after 0 iterations") != std::string::npos);  // detected at once
  CHECK(r.err.find("increment 2") != std::string::npos);         // which increment
  CHECK(r.err.find("the last good state (after increment 1") != std::string::npos);
  // The last good state: increment 1 done, its history row, readable.
  REQUIRE(fs::exists(out / "checkpoint.h5"));
  const auto c = lpm::output::read_checkpoint(out / "checkpoint.h5");
  CHECK(c.state.increment == 2);
  CHECK(c.state.lambda == doctest::Approx(0.25));
  CHECK(c.state.history.size() == 1);
  for (double u : c.state.displacement) CHECK(std::isfinite(u));
  const auto h = read_csv(out / "history.csv");  // rows of the good increments only, all finite
  CHECK(h.at("increment").size() == 1);
  // The checkpoint belongs to the scene and a restart from it is accepted: it resumes at
  // increment 2 and stops there again, the same way.
  const auto v = run(
      "--config " + quote(config) + " --validate --restart " + quote(out / "checkpoint.h5"), dir);
  INFO(v.out);
  CHECK(v.exit_code == 0);
  CHECK(v.out.find("belongs to this scene (1 of 4 increments done") != std::string::npos);
  const auto again = run("--config " + quote(config) + " --output " + quote(dir / "again") +
                             " --restart " + quote(out / "checkpoint.h5"),
                         dir);
  INFO(again.err);
  CHECK(again.exit_code == 1);
  CHECK(again.err.find("resuming from") != std::string::npos);
  CHECK(again.err.find("diverged") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE(
    "hard 8: growing residual (explicit step made unstable) is detected within a bounded number of "
    "iterations") {
  // Library: masses computed for the true stiffness, then every spring made 100× stiffer, so the
  // explicit step is 10× beyond its stability limit (λmax(M⁻¹K) ≈ 400 > 4). ADR must stop with
  // RunError ("residual grew") after a bounded number of iterations, not run to max_iterations.
  const json scene = failing_bar(
      12, 2, clamped_bar_boundary({{"displacement", {{"x", 0.01}}}, {"fix", {"y", "z"}}}), 2);
  json elastic = scene;
  elastic.erase("failure");
  elastic["solver"] = {{"method", "adr"}};  // the explicit step is what is made unstable
  auto model = lpm::test::model_from(elastic.dump());
  lpm::app::RunOptions options;
  options.output_directory = scratch("unstable_lib");
  options.quiet = true;
  lpm::app::Simulation sim(model, options);
  for (auto& k : model.constants.k) k *= 100;
  for (auto& t : model.constants.T) t *= 100;
  std::string message;
  try {
    sim.run();
  } catch (const lpm::RunError& e) {
    message = e.what();
  }
  MESSAGE(message);
  REQUIRE(!message.empty());
  CHECK(message.find("diverged") != std::string::npos);
  std::smatch m;
  REQUIRE(std::regex_search(message, m, std::regex("in ([0-9]+) iterations")));
  CHECK(std::stoi(m[1]) < 200);
  CHECK(sim.state().lambda == 0.0);  // nothing accepted
  CHECK(sim.history().empty());
  fs::remove_all(options.output_directory);
}
