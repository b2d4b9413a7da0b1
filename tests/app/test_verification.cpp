// The cheapest cases of tools/verify (docs/verification.md) as regular tests: lpm-dr against
// Pagano's exact solutions, CLT and the CalculiX reference. The scenes are those of tools/verify
// (tests/app/verification/*.json, written by `tools/verify --write-test-scenes`); the exact values
// come from tools/lpm_ref at the same sample points, the tolerances from the convergence measured
// by tools/verify (errors in %, negative = lattice value smaller in magnitude).
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../support/cli.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scene(const std::string& name) {
  return fs::path(LPM_SOURCE_DIR) / "tests" / "app" / "verification" / (name + ".json");
}

fs::path run_scene(const std::string& name) {
  const auto out =
      fs::temp_directory_path() / ("lpm_verify_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string cmd = std::string(LPM_BINARY) + " --config " + scene(name).string() +
                          " --output " + out.string() + " --threads 2 --quiet > /dev/null 2> " +
                          (fs::temp_directory_path() / (name + ".err")).string();
  REQUIRE(std::system(cmd.c_str()) == 0);
  return out;
}

using lpm::test::Columns;
using lpm::test::read_csv;

// The last row of history.csv, by column name.
std::map<std::string, double> last_history_row(const fs::path& path) {
  const auto cols = read_csv(path);
  std::map<std::string, double> row;
  for (const auto& [k, v] : cols) row[k] = v.back();
  return row;
}

// Linear interpolation of v(z) at z0 (z ascending).
double at(const std::vector<double>& z, const std::vector<double>& v, double z0) {
  for (std::size_t i = 0; i + 1 < z.size(); ++i)
    if (z0 >= z[i] && z0 <= z[i + 1])
      return v[i] + (v[i + 1] - v[i]) * (z0 - z[i]) / (z[i + 1] - z[i]);
  FAIL("z0 outside the profile");
  return 0;
}

double error_pct(double value, double exact) {
  return 100.0 * (value / exact - 1.0);
}

constexpr double kPi = 3.14159265358979323846;

}  // namespace

TEST_CASE("cylindrical bending [0/90/0], S = 4, 4 layers per ply, against Pagano (1969)") {
  // E2 = 1e6, h = 1, L = 4, q0 = 1; 1176 particles, < 1 s.
  const auto out = run_scene("cyl_S4_n4");
  const auto c = read_csv(out / "profiles" / "centre.csv");
  const auto e = read_csv(out / "profiles" / "edge.csv");
  const double S = 4, h = 1, R = 1.0 / 24;
  std::vector<double> zc, ze;
  for (double z : c.at("z")) zc.push_back(z - h / 2);
  for (double z : e.at("z")) ze.push_back(z - h / 2);
  REQUIRE(zc.size() == 12);
  CHECK(c.at("x").front() - R == doctest::Approx(S / 2));  // the centre column is at x' = L/2

  // Mid-plane centre deflection w̄ = 100 E2 |w| / (q0 h S^4); exact 2.88723 (tools/lpm_ref).
  const double w_bar = -100 * 1e6 * at(zc, c.at("uz"), 0.0) / (h * std::pow(S, 4));
  const double w_err = error_pct(w_bar, 2.8872251589521247);
  MESSAGE("w_bar = " << w_bar << " (error " << w_err << " %)");
  // Measured: -1.01 % here; -0.94 % (8 layers/ply), -0.73 % (12): first order with a large
  // second-order term (docs/verification.md). The band is the measured value ± 0.5 %.
  CHECK(w_err > -1.5);
  CHECK(w_err < -0.5);

  // sigma_x / (q0 S^2) on the top particle layer (z = h/2 - R), exact -0.89329 at that point.
  const double sx_top = c.at("sxx").back() / (S * S);
  const double sx_err = error_pct(sx_top, -0.89329);
  MESSAGE("sx_bar(top layer) = " << sx_top << " (error " << sx_err << " %)");
  CHECK(std::abs(sx_err) < 1.5);  // measured -0.81 % (and -1.58 % at 8 and 12 layers/ply)

  // tau_xz / (q0 S) at the mid-plane, next to the support (x' = 2R), mapped to x = 0 by
  // cos(pi x'/L); exact -0.35803 at those points.
  const double xe = e.at("x").front() - R;
  const double txz = at(ze, e.at("sxz"), 0.0) / S / std::cos(kPi * xe / S);
  const double txz_err = error_pct(txz, -0.35803);
  MESSAGE("txz_bar(mid) = " << txz << " (error " << txz_err << " %)");
  CHECK(txz_err > 2.5);  // measured +4.06 %; +1.51 % at 8 and +0.98 % at 12 layers/ply
  CHECK(txz_err < 5.5);
}

TEST_CASE("Pagano plate [0/90/0], S = 4, 2 layers per ply (full plate), against Pagano (1970)") {
  // 3750 particles, ~1 s. Coarse: 2 layers per ply is the smallest lattice that carries the stack.
  const auto out = run_scene("platefull_0-90-0_S4_n2");
  const auto c = read_csv(out / "profiles" / "centre.csv");
  std::vector<double> zc;
  for (double z : c.at("z")) zc.push_back(z - 0.5);
  const double w_bar = -100 * 1e6 * at(zc, c.at("uz"), 0.0) / std::pow(4.0, 4);
  const double w_err = error_pct(w_bar, 2.0059145);  // exact w̄(a/2, b/2, 0), Pagano: 2.0059
  MESSAGE("w_bar = " << w_bar << " (error " << w_err << " %)");
  // Measured +4.78 % here, +1.40 % (3 layers/ply), +0.41 % (4): converging faster than R^1.
  CHECK(w_err > 3.5);
  CHECK(w_err < 6.0);
  // The history reports the total of the distributed load: q0 Σ sin sin (2R)^2 over the loaded
  // columns, (2R cot(pi 2R / 2a))^2 q0 = 6.4606 here, which tends to 4 a b q0 / pi^2 = 6.4846.
  const auto row = last_history_row(out / "history.csv");
  const double d = 1.0 / 6, sum = d / std::tan(kPi * d / 8);
  CHECK(row.at("load_fz") == doctest::Approx(-sum * sum).epsilon(1e-9));
  CHECK(row.at("load_fz") == doctest::Approx(-4 * 16 / (kPi * kPi)).epsilon(0.005));
}

TEST_CASE(
    "[0/90]s IM7/8552 coupon in tension, 2 layers per ply: modulus against CLT and F/u against "
    "FE") {
  // 12960 particles, ~10-25 s on a loaded 2-core machine.
  const auto out = run_scene("tension_n2");
  const auto row = last_history_row(out / "history.csv");
  const double F = row.at("right_fx");
  const double eps =
      (row.at("m2_ux") - row.at("m1_ux")) / 5.0;  // monitor layers at x' = 2.5 and 7.5 mm
  const double E = F / (2.5 * 1.0) / eps;
  const double E_err = error_pct(E, 90648.13);  // CLT Ex of the free laminate (tools/lpm_ref)
  MESSAGE("E_gauge = " << E << " MPa (error against CLT " << E_err << " %)");
  // Measured -0.81 % here; -0.57 % (3 layers/ply), -0.46 % (4): the lattice's free surfaces are
  // softer, the error falls roughly as R^0.8.
  CHECK(E_err > -1.2);
  CHECK(E_err < -0.4);
  const double Fu_err = error_pct(F / 0.02, 22644.7);  // CalculiX C3D20R, docs/fe_reference.md
  MESSAGE("F/u = " << F / 0.02 << " N/mm (error against FE " << Fu_err << " %)");
  CHECK(Fu_err > -1.0);  // measured -0.67 %; -0.44 % and -0.32 % at 3 and 4 layers/ply
  CHECK(Fu_err < -0.2);
}
