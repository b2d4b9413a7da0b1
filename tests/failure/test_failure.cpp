// Progressive failure against the references of docs/theory.md §9 and the acceptance
// criteria: ply strengths (UD 0°, UD 90°), first-ply and final failure of a [0/90]s coupon (CLT), a
// double-cantilever beam (corrected beam theory) and the breaking protocol (batch vs single
// bond, bond symmetry after every row, no NaN).
// The references are computed here from the material data, never taken from the engine.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../support/coupon.hpp"
#include "lpm/app/model.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/failure/failure.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double E1 = 171420, E2 = 9080, G12 = 5290, G13 = 5290, nu12 = 0.32, Xt = 2326, Yt = 62.3;

json im7(const json& failure) {
  return {{"E1", E1},    {"E2", E2},     {"E3", E2},     {"G12", G12},   {"G13", G13},
          {"G23", 3500}, {"nu12", nu12}, {"nu13", nu12}, {"nu23", 0.30}, {"failure", failure}};
}
const json kStrength = {{"criterion", "strength"}, {"Xt", Xt}, {"Yt", Yt}, {"S12", 92.3}};

/// A coupon L × W with the given plies (angle, thickness), rollers at both ends (x only, `grip`
/// layers) and two pins against rigid-body motion; the right end is pulled by `pull` along x.
/// The plain lattice (lattice.surface_correction "off"): the strength numbers of docs/failure.md.
json coupon(double R, double L, double W, const std::vector<std::pair<double, double>>& plies,
            double pull, int increments, const json& failure_material = kStrength) {
  json stack = json::array();
  double T = 0;
  for (const auto& [angle, t] : plies) {
    stack.push_back({{"material", "m"}, {"angle", angle}, {"thickness", t}});
    T += t;
  }
  return {{"title", "coupon"},
          {"units", "mm-N-MPa"},
          {"lattice", {{"radius", R}, {"surface_correction", "off"}}},
          {"materials", {{"m", im7(failure_material)}}},
          {"laminate", {{"plies", stack}}},
          {"specimen", {{"length", L}, {"width", W}}},
          {"boundary", lpm::test::roller_coupon_boundary(R, W, T, pull)},
          {"loading", {{"increments", increments}}},
          {"failure", {{"enabled", true}, {"max_rebalances", 2000}}},
          {"output", {{"vtk_every", 0}, {"checkpoint_every", 0}}}};
}

struct Run {
  std::vector<lpm::output::HistoryRow> history;
  lpm::app::RunSummary summary;
  int right = -1;  // index of the loaded group
  bool symmetric_every_row = true;
  bool finite_every_row = true;
  std::int64_t rows_checked = 0;
  lpm::app::Model model;  // at the end of the run (bond states included)
};

bool finite_row(const lpm::output::HistoryRow& r) {
  if (!std::isfinite(r.strain_energy) || !std::isfinite(r.external_work) ||
      !std::isfinite(r.released_energy) || !std::isfinite(r.residual))
    return false;
  for (double v : r.group_values)
    if (!std::isfinite(v)) return false;
  return true;
}

/// The solver method of the scenes that do not set one: the default, or LPM_TEST_SOLVER (so the
/// whole file runs with each method: tests/CMakeLists.txt registers those runs). A method name
/// ending in "+local" also turns on local re-equilibration (solver.local) where a scene does not
/// set it.
json with_test_solver(json scene) {
  if (const char* env = std::getenv("LPM_TEST_SOLVER")) {
    std::string method = env;
    const bool local = method.ends_with("+local");
    if (local) method.resize(method.size() - 6);
    if (!scene.contains("solver") || !scene["solver"].contains("method"))
      scene["solver"]["method"] = method;
    if (local && !scene["solver"].contains("local")) scene["solver"]["local"] = json::object();
  }
  return scene;
}

Run run(const json& scene_in, const std::string& name, int threads = 2) {
  const json scene = with_test_solver(scene_in);
  auto model = lpm::app::build_model(lpm::config::parse_scene(scene.dump(), name + ".json"));
  lpm::app::RunOptions options;
  options.output_directory =
      fs::temp_directory_path() / ("lpm_failure_" + name + "_" + std::to_string(::getpid()));
  options.quiet = true;
  options.threads = threads;
  fs::remove_all(options.output_directory);
  Run out;
  lpm::app::Simulation sim(model, options);
  // Both ends of every bond agree after every row (i→j broken ⇔ j→i broken), and nothing is NaN.
  lpm::app::RunCallbacks callbacks;
  callbacks.on_row = [&out](const lpm::app::Simulation& s, lpm::app::RowKind) {
    ++out.rows_checked;
    const auto& bonds = s.model().bonds;
    for (std::uint32_t b = 0; b < bonds.num_bond_ends(); ++b)
      if (bonds.state[b] != bonds.state[bonds.mate(b)]) out.symmetric_every_row = false;
    if (!finite_row(s.history().back())) out.finite_every_row = false;
    for (double u : s.displacement())
      if (!std::isfinite(u)) out.finite_every_row = false;
  };
  sim.add_observer(callbacks);
  out.summary = sim.run();
  out.history = sim.history();
  for (std::size_t g = 0; g < model.boundary.groups.size(); ++g)
    if (model.boundary.groups[g].name == "right" || model.boundary.groups[g].name == "top")
      out.right = static_cast<int>(g);
  out.model = model;
  fs::remove_all(options.output_directory);
  return out;
}

double ux(const Run& r, std::size_t row) {
  return r.history[row].group_values[6 * r.right + 0];
}
double fx(const Run& r, std::size_t row) {
  return r.history[row].group_values[6 * r.right + 3];
}

double peak_force(const Run& r) {
  double peak = 0;
  for (std::size_t i = 0; i < r.history.size(); ++i) peak = std::max(peak, fx(r, i));
  return peak;
}

std::size_t first_break_row(const Run& r) {
  for (std::size_t i = 0; i < r.history.size(); ++i)
    if (r.history[i].broken_bonds > 0) return i;
  return r.history.size();
}

}  // namespace

TEST_CASE(
    "UD 0 coupon, strength criterion: peak stress within 5 % of Xt, fibre bonds break first") {
  // 2.5 × 1 × 0.5 mm, R = 0.0625 (640 particles): E11 of the lattice is within 1 % of E1.
  auto scene = coupon(0.0625, 2.5, 1.0, {{0, 0.5}}, 0.04, 40);
  scene["failure"]["batch_fraction"] = 0.98;
  scene["failure"]["stop_at_load_fraction"] = 0.5;
  // Without scatter the first row breaks the fibre bonds of every cross-section at once and the
  // particles left with bonds in one plane only would be removed in the same row
  // (failure.remove_mechanisms), their matrix bonds counted in it: the order of the families is
  // checked with the removal off, the peak with both.
  scene["failure"]["remove_mechanisms"] = false;
  const auto r = run(scene, "ud0");
  scene["failure"].erase("remove_mechanisms");
  const auto with_removal = run(scene, "ud0_removal");
  CHECK(std::abs(peak_force(with_removal) / peak_force(r) - 1) < 0.01);
  CHECK(first_break_row(with_removal) == first_break_row(r));
  const double peak_stress = peak_force(r) / (1.0 * 0.5);
  MESSAGE("UD 0: peak " << peak_stress << " MPa vs Xt " << Xt << " ("
                        << 100 * (peak_stress / Xt - 1) << " %), " << r.history.size() << " rows, "
                        << r.summary.broken_bonds << " bonds");
  CHECK(std::abs(peak_stress / Xt - 1) < 0.05);
  const auto first = first_break_row(r);
  REQUIRE(first < r.history.size());
  CHECK(r.history[first].broken_by_group[0] > 0);            // fibre
  CHECK(r.history[first].broken_by_group[1] == 0);           // no matrix bond before the fibres go
  CHECK(fx(r, r.history.size() - 1) < 0.5 * peak_force(r));  // it broke
  CHECK(r.symmetric_every_row);
  CHECK(r.finite_every_row);
}

TEST_CASE(
    "UD 90 coupon, strength criterion: peak stress within 5 % of Yt, transverse bonds first") {
  // 1 × 4 × 2 mm, R = 0.0625 (4096 particles). The loaded end layers and their neighbours are a
  // no-fail zone (tabs): without it the first bonds break where the prescribed end face meets the
  // free surfaces, 4 % below Yt/E2, a grip artefact as in a real coupon failing at its tabs.
  auto scene = coupon(0.0625, 1.0, 4.0, {{90, 2.0}}, 0.01, 20);
  scene["failure"]["stop_at_load_fraction"] = 0.97;
  scene["failure"]["no_fail"] = {{{"face", "x-"}, {"layers", 2}}, {{"face", "x+"}, {"layers", 2}}};
  const auto r = run(scene, "ud90");
  const double peak_stress = peak_force(r) / (4.0 * 2.0);
  MESSAGE("UD 90: peak " << peak_stress << " MPa vs Yt " << Yt << " ("
                         << 100 * (peak_stress / Yt - 1) << " %), " << r.history.size() << " rows, "
                         << r.summary.broken_bonds << " bonds");
  CHECK(std::abs(peak_stress / Yt - 1) < 0.05);
  const auto first = first_break_row(r);
  REQUIRE(first < r.history.size());
  CHECK(r.history[first].broken_by_group[1] > 0);  // matrix (transverse) bonds
  CHECK(r.history[first].broken_by_group[0] == 0);
  // The crack is in the gauge: no bond with an end in the no-fail zone (2 layers per end) broke.
  const auto& m = r.model;
  std::int64_t broken_in_zone = 0;
  for (std::size_t i = 0; i < m.particles.size(); ++i) {
    const int k = m.particles.site[3 * i];
    if (k >= 2 && k < m.grid.nx - 2) continue;
    for (std::uint32_t b = m.bonds.row_begin[i]; b < m.bonds.row_begin[i + 1]; ++b)
      broken_in_zone += m.bonds.state[b] != lpm::bonds::kIntact;
  }
  CHECK(broken_in_zone == 0);
  CHECK(r.symmetric_every_row);
  CHECK(r.finite_every_row);
}

TEST_CASE(
    "[0/90]s coupon: 90-degree transverse bonds fail first at the CLT strain, stiffness drops, "
    "fibres fail at Xt/E1") {
  // CLT (plane stress, reduced stiffnesses) for the first-ply failure strain: the 90° plies'
  // transverse stress σ2 = Q22 εx + Q12 εy reaches Yt, with εy = −(A12/A22) εx of the laminate.
  const double nu21 = nu12 * E2 / E1, d = 1 - nu12 * nu21;
  const double Q11 = E1 / d, Q22 = E2 / d, Q12 = nu12 * E2 / d;
  const double A12 = 2 * Q12, A22 = Q11 + Q22;  // equal 0° and 90° thickness
  const double ey_over_ex = -A12 / A22;
  const double strain_fpf = Yt / (Q22 + Q12 * ey_over_ex);
  // Fibre failure of the 0° plies: their fibre strain equals εx, so the a1 bonds reach Xt/E1
  // at εx = Xt/E1 (the strength criterion's fibre stretch).
  const double strain_final = Xt / E1;

  const double R = 0.0625, L = 1.5, W = 0.5;
  auto scene =
      coupon(R, L, W, {{0, 0.25}, {90, 0.25}, {90, 0.25}, {0, 0.25}}, 0.016 * (L - 2 * R), 40);
  scene["failure"]["batch_fraction"] = 0.98;
  scene["failure"]["stop_at_load_fraction"] = 0.5;
  // Without scatter the first row breaks the transverse bonds of the 90° plies everywhere at once;
  // the 90° particles left with bonds in the y–z plane only are then removed in the same row
  // (failure.remove_mechanisms), their fibre (y) bonds counted in it. The order of the families
  // is checked with the removal off, the peak and first break with both.
  scene["failure"]["remove_mechanisms"] = false;
  const auto r = run(scene, "crossply");
  scene["failure"].erase("remove_mechanisms");
  const auto with_removal = run(scene, "crossply_removal");
  CHECK(std::abs(peak_force(with_removal) / peak_force(r) - 1) < 0.01);
  CHECK(first_break_row(with_removal) == first_break_row(r));
  const double gauge = L - 2 * R;  // between the centres of the loaded end layers
  const auto first = first_break_row(r);
  REQUIRE(first < r.history.size());
  const double strain_first = ux(r, first) / gauge;
  // Peak (final failure) and its strain.
  std::size_t peak_row = 0;
  for (std::size_t i = 0; i < r.history.size(); ++i)
    if (fx(r, i) > fx(r, peak_row)) peak_row = i;
  const double strain_peak = ux(r, peak_row) / gauge;
  const double k_initial = fx(r, 0) / ux(r, 0);
  const double k_secant = fx(r, peak_row) / ux(r, peak_row);
  MESSAGE("[0/90]s: first break at strain "
          << strain_first << " vs CLT " << strain_fpf << " ("
          << 100 * (strain_first / strain_fpf - 1) << " %), final failure at " << strain_peak
          << " vs Xt/E1 " << strain_final << " (" << 100 * (strain_peak / strain_final - 1)
          << " %), secant/initial " << k_secant / k_initial << ", " << r.history.size() << " rows, "
          << r.summary.broken_bonds << " bonds");
  // The first bonds to break are transverse (matrix) bonds of the 90° plies.
  CHECK(r.history[first].broken_by_group[1] > 0);
  CHECK(r.history[first].broken_by_group[0] == 0);
  CHECK(std::abs(strain_first / strain_fpf - 1) < 0.05);
  CHECK(k_secant < 0.99 * k_initial);
  CHECK(std::abs(strain_peak / strain_final - 1) < 0.10);
  CHECK(r.history[peak_row + 1 < r.history.size() ? peak_row + 1 : peak_row].broken_by_group[0] >
        0);
  CHECK(r.symmetric_every_row);
  CHECK(r.finite_every_row);
}

namespace {

/// Double-cantilever beam: two 0° arms of thickness h, width b, pre-crack of length a in the
/// mid-plane (a delamination cut-out), the arms' ends opened by ±delta, the far end held in x, y.
/// Free-face rule "mirror" (the side faces cut the crack front).
json dcb(double R, double a, double L, double b, double h, double delta, int increments,
         double G1c) {
  const double s = 2 * R;
  const json energy = {{"criterion", "energy"}, {"G1c", G1c}, {"G2c", 4 * G1c}};
  json m = im7(energy);
  return {
      {"title", "dcb"},
      {"units", "mm-N-MPa"},
      {"lattice", {{"radius", R}, {"surface_correction", "mirror"}}},
      {"materials", {{"m", m}}},
      {"laminate",
       {{"plies",
         {{{"material", "m"}, {"angle", 0}, {"thickness", h}},
          {{"material", "m"}, {"angle", 0}, {"thickness", h}}}},
        {"interface", {{"failure", energy}}}}},
      {"specimen",
       {{"length", L},
        {"width", b},
        {"cutouts", {{{"type", "delamination"}, {"z", h}, {"from", {0, 0}}, {"to", {a, b}}}}}}},
      {"boundary",
       {{{"name", "top"},
         {"region", {{"box", {{0, 0, h}, {s, b, 2 * h}}}}},
         {"displacement", {{"z", delta}}}},
        {{"name", "bottom"},
         {"region", {{"box", {{0, 0, 0}, {s, b, h}}}}},
         {"displacement", {{"z", -delta}}}},
        {{"name", "far"}, {"region", {{"face", "x+"}}}, {"fix", {"x", "y"}}}}},
      {"loading", {{"increments", increments}}},
      {"failure", {{"enabled", true}, {"stop_at_load_fraction", 0.9}, {"max_rebalances", 2000}}},
      {"output", {{"vtk_every", 0}, {"checkpoint_every", 0}}}};
}

}  // namespace

TEST_CASE(
    "double-cantilever beam, energy criterion: compliance and critical load against beam theory") {
  // 20 × 1 × 2 mm, arms h = 1 mm of 4 layers, a = 10 mm, R = 0.125 (2560 particles).
  const double R = 0.125, a = 10, L = 20, b = 1, h = 1, G1c = 0.21;
  const auto r = run(dcb(R, a, L, b, h, 0.3, 30, G1c), "dcb");
  // Corrected beam theory (root rotation, Williams 1989 / ISO 15024 / ASTM D6671): a → a + χh
  // with χ = sqrt(E11/(11 G13) · (3 − 2 (Γ/(1+Γ))²)), the root over the whole product (χ = 2.02
  // here; taking it over the first factor only gives 2.38), Γ = 1.18 sqrt(E11 E22)/G13. The load
  // acts on the first particle column, half a spacing in from the end, and the pre-crack ends at
  // a + R/2 on average (diagonals crossing at x = a are cut, the next normal bond is at a + R).
  const double Gamma = 1.18 * std::sqrt(E1 * E2) / G13;
  const double chi = std::sqrt(E1 / (11 * G13) * (3 - 2 * std::pow(Gamma / (1 + Gamma), 2)));
  const double a_eff = a + R / 2 - R + chi * h;
  const double C_beam = 8 * std::pow(a_eff, 3) / (E1 * b * h * h * h);
  const double P_beam = (b / a_eff) * std::sqrt(G1c * E1 * h * h * h / 12);
  const double P_plain =
      (b / a) * std::sqrt(G1c * E1 * h * h * h / 12);  // the formula, no root rotation
  const double C =
      2 * r.history[0].group_values[6 * r.right + 2] / r.history[0].group_values[6 * r.right + 5];
  double P_max = 0;
  for (const auto& row : r.history) P_max = std::max(P_max, row.group_values[6 * r.right + 5]);
  const auto first = first_break_row(r);
  REQUIRE(first < r.history.size());
  MESSAGE("DCB: C " << C << " vs corrected beam theory " << C_beam << " (" << 100 * (C / C_beam - 1)
                    << " %); P_c " << P_max << " vs " << P_beam << " ("
                    << 100 * (P_max / P_beam - 1) << " %), vs the uncorrected " << P_plain << " ("
                    << 100 * (P_max / P_plain - 1) << " %); " << r.history.size() << " rows, "
                    << r.summary.broken_bonds << " bonds");
  // Measured (deterministic for any thread count), free-face rule "mirror": C +11.4 % over
  // corrected beam theory; the twin rule, stiffer in bending (docs/surface_correction.md), gave
  // +9.5 %, the plain lattice +12.3 % (docs/failure.md). A bracket around the measured value, not a
  // bound, so that a change in either direction fails.
  CHECK(C / C_beam - 1 > 0.105);
  CHECK(C / C_beam - 1 < 0.12);
  // Only interface bonds break: the crack runs along the pre-crack plane.
  CHECK(r.history.back().broken_by_group[3] == r.history.back().broken_bonds);
  // Measured: P_c −18.75 % with the mirror rule; −14.8 % with the twin rule (fracture energy by the
  // energy balance 0.75 G1c at this resolution), −21.8 % plain (0.66 G1c; docs/failure.md).
  // Bracketed like the compliance.
  CHECK(P_max / P_beam - 1 > -0.20);
  CHECK(P_max / P_beam - 1 < -0.175);
  // The crack grows stably after the peak: the load falls while the opening grows.
  CHECK(r.history.back().group_values[6 * r.right + 5] < P_max);
  CHECK(r.symmetric_every_row);
  CHECK(r.finite_every_row);
}

TEST_CASE(
    "breaking protocol: a batch within the fraction and the single most critical bond give the "
    "same peak") {
  // Edge-notched [0/90]s coupon (1 × 0.5 × 0.5 mm, R = 0.03125, 4 layers per ply, 4096
  // particles), strength criterion: the 90° plies crack and the 0° plies split from the notch
  // long before the peak (measured: first break in row 4, peak after ~750 broken bonds), so the
  // peak depends on the whole breaking sequence. batch_fraction 1 (the single most critical bond,
  // or exact ties) and 0.9 (every bond within 10 % of it) must give the same peak within 2 %.
  std::vector<double> peaks;
  for (const double fraction : {1.0, 0.9}) {
    auto scene =
        coupon(0.03125, 1.0, 0.5, {{0, 0.125}, {90, 0.125}, {90, 0.125}, {0, 0.125}}, 0.02, 24);
    scene["specimen"]["cutouts"] = {
        {{"type", "notch"}, {"from", {0.5, 0.0}}, {"to", {0.5, 0.125}}}};
    scene["failure"]["batch_fraction"] = fraction;
    scene["failure"]["stop_at_load_fraction"] = 0.9;
    const auto r = run(scene, "batch" + std::to_string(fraction));
    peaks.push_back(peak_force(r));
    MESSAGE("batch_fraction " << fraction << ": peak " << peaks.back() << ", " << r.history.size()
                              << " rows, " << r.summary.broken_bonds << " bonds");
    CHECK(r.symmetric_every_row);
    CHECK(r.finite_every_row);
    CHECK(r.rows_checked >=
          static_cast<std::int64_t>(r.history.size()));  // + rows of cut-back steps
    std::size_t peak_row = 0;
    for (std::size_t i = 0; i < r.history.size(); ++i)
      if (fx(r, i) > fx(r, peak_row)) peak_row = i;
    CHECK(first_break_row(r) + 20 < peak_row);  // the peak comes after many rows of breaking
  }
  CHECK(std::abs(peaks[1] / peaks[0] - 1) < 0.02);
}

namespace {

/// Edge-notched UD 0° coupon opened like a compact-tension specimen: L × W × T, a notch of length a
/// from the x = 0 edge along y = W/2 (through the thickness), the arms' end columns pulled apart in
/// y by ±delta, the far end held in x and y. The crack runs parallel to the fibres (mode I,
/// matrix): stable under displacement control, unlike a notched coupon in tension.
json compact_tension(double R, double delta, int increments) {
  const double L = 4, W = 2, T = 0.5, a = 1.5, h = 2 * R;
  const json energy = {{"criterion", "energy"}, {"G1c", 0.21}, {"G2c", 0.84}};
  return {{"title", "compact tension"},
          {"units", "mm-N-MPa"},
          {"lattice", {{"radius", R}, {"surface_correction", "mirror"}}},
          {"materials", {{"m", im7(energy)}}},
          {"laminate", {{"plies", {{{"material", "m"}, {"angle", 0}, {"thickness", T}}}}}},
          {"specimen",
           {{"length", L},
            {"width", W},
            {"cutouts", {{{"type", "notch"}, {"from", {0, W / 2}}, {"to", {a, W / 2}}}}}}},
          {"boundary",
           {{{"name", "top"},
             {"region", {{"box", {{0, W / 2, 0}, {h, W, T}}}}},
             {"displacement", {{"y", delta}}}},
            {{"name", "bottom"},
             {"region", {{"box", {{0, 0, 0}, {h, W / 2, T}}}}},
             {"displacement", {{"y", -delta}}}},
            {{"name", "far"}, {"region", {{"face", "x+"}}}, {"fix", {"x", "y"}}},
            {{"name", "pin"}, {"region", {{"box", {{L - h, 0, 0}, {L, h, h}}}}}, {"fix", {"z"}}}}},
          {"loading", {{"increments", increments}}},
          {"failure", {{"enabled", true}, {"max_rebalances", 2000}}},
          {"output", {{"vtk_every", 0}, {"checkpoint_every", 0}}}};
}

}  // namespace

TEST_CASE(
    "energy criterion: the energy a notched coupon dissipates changes < 10 % between R and R/2") {
  // The compact-tension coupon above (4 × 2 × 0.5 mm, notch 1.5 mm) at R = 0.125 (256 particles,
  // 2 layers through the thickness) and R = 0.0625 (2 048), opened to ±0.03 mm: the crack has run
  // about two thirds of the ligament. Compared: the energy dissipated, W − U (external work minus
  // the strain energy left), and the same per unit of new crack area (broken matrix bonds × 4R²),
  // i.e. the lattice's fracture energy. docs/theory.md §9's s_c ∝ R^-½ is what makes them
  // independent of R.
  std::vector<double> dissipated, fracture_energy;
  for (const double R : {0.125, 0.0625}) {
    const auto r = run(compact_tension(R, 0.03, 30), "ct" + std::to_string(R));
    const auto& last = r.history.back();
    const double area = static_cast<double>(last.broken_by_group[1]) * 4 * R * R;
    REQUIRE(area > 0.5);  // of a 2.5 × 0.5 mm ligament
    dissipated.push_back(last.external_work - last.strain_energy);
    fracture_energy.push_back(dissipated.back() / area);
    MESSAGE("compact tension R = " << R << ": W − U " << dissipated.back() << " N·mm, crack area "
                                   << area << " mm², fracture energy " << fracture_energy.back()
                                   << " N/mm (" << fracture_energy.back() / 0.21 << " G1c), "
                                   << r.history.size() << " rows, " << r.summary.broken_bonds
                                   << " bonds");
    CHECK(last.broken_by_group[0] == 0);  // no fibre breaks: the crack runs along the fibres
    CHECK(r.symmetric_every_row);
    CHECK(r.finite_every_row);
  }
  MESSAGE("R/2 vs R: dissipated " << 100 * (dissipated[1] / dissipated[0] - 1)
                                  << " %, fracture energy "
                                  << 100 * (fracture_energy[1] / fracture_energy[0] - 1) << " %");
  CHECK(std::abs(dissipated[1] / dissipated[0] - 1) < 0.10);
  CHECK(std::abs(fracture_energy[1] / fracture_energy[0] - 1) < 0.10);
}

TEST_CASE(
    "one equilibrium whichever solver: ADR, Newton-PCG, Newton-factor (and Newton-AMG when built) "
    "give the same first break and peak on a notched cross-ply with scatter") {
  // Edge-notched [0/90]s coupon 1.5 × 0.75 × 1 mm, R = 0.0625 (2 layers per ply, 2 304
  // particles), 2 % strength scatter: the breaking sequence depends on which bond is most critical
  // at each converged state, so the methods must agree on the equilibria, not only on the elastic
  // response. Targets (the failure-at-scale issue): first-break load within 0.2 %, peak within
  // 0.5 %.
  std::vector<double> first, peak;
  std::vector<std::int64_t> broken;
  std::vector<std::string> methods = {"adr", "newton-pcg", "newton-factor"};
#ifdef LPM_HAVE_HYPRE
  methods.push_back("newton-amg");
#endif
  // Local re-equilibration before each failure row's global solve (solver.local): the same
  // equilibria, reached from another starting point.
  methods.push_back("newton-factor+local");
  // And cascade rows relaxed to 1e-3 only, every cascade ended at the full tolerance
  // (solver.cascade_tolerance): other intermediate states, the same end of every step.
  methods.push_back("newton-factor+local+cascade");
  for (const auto& name : methods) {
    const bool cascade = name.ends_with("+cascade");
    std::string method = cascade ? name.substr(0, name.size() - 8) : name;
    const bool local = method.ends_with("+local");
    if (local) method.resize(method.size() - 6);
    auto scene =
        coupon(0.0625, 1.5, 0.75, {{0, 0.25}, {90, 0.25}, {90, 0.25}, {0, 0.25}}, 0.02, 20);
    scene["specimen"]["cutouts"] = {
        {{"type", "notch"}, {"from", {0.75, 0.0}}, {"to", {0.75, 0.25}}}};
    scene["failure"]["scatter"] = 0.02;
    scene["failure"]["stop_at_load_fraction"] = 0.8;
    scene["solver"]["method"] = method;
    // The reference, ADR, relaxes every row to the tolerance; the others run with the default
    // cascade tolerance (100 × the tolerance) unless the variant says 1e-3.
    if (method == "adr") scene["solver"]["cascade_tolerance"] = 1e-6;
    if (local) scene["solver"]["local"] = {{"hops", 2}, {"growths", 1}};
    if (cascade) scene["solver"]["cascade_tolerance"] = 1e-3;
    const auto r =
        run(scene, "methods_" + method + (local ? "_local" : "") + (cascade ? "_cascade" : ""));
    const auto row = first_break_row(r);
    REQUIRE(row > 0);
    REQUIRE(row < r.history.size());
    first.push_back(fx(r, row - 1));
    peak.push_back(peak_force(r));
    broken.push_back(r.summary.broken_bonds);
    MESSAGE(name << ": load at the first break " << first.back() << ", peak " << peak.back() << ", "
                 << r.history.size() << " rows, " << r.summary.broken_bonds << " bonds, "
                 << r.summary.total_iterations << " iterations, " << r.summary.wall_seconds
                 << " s");
    CHECK(r.symmetric_every_row);
    CHECK(r.finite_every_row);
    if (cascade) {
      // Every step ends at the full tolerance (1e-6), its last row tightened; rows inside the
      // cascades stopped earlier. The history's very last row may be a post-peak stop.
      int loose_rows = 0, step_ends = 0;
      for (std::size_t i = 0; i + 1 < r.history.size(); ++i) {
        const auto& here = r.history[i];
        const auto& next = r.history[i + 1];
        const bool step_end =
            next.increment != here.increment || next.load_factor != here.load_factor;
        if (step_end) {
          ++step_ends;
          CHECK(here.residual <= 1e-6);
        }
        loose_rows += here.residual > 1e-6;
      }
      MESSAGE("cascade tolerance: " << loose_rows << " rows above 1e-6, " << step_ends
                                    << " step ends");
      CHECK(loose_rows > 0);
    }
  }
  for (std::size_t m = 1; m < first.size(); ++m) {
    CAPTURE(m);
    CHECK(std::abs(first[m] / first[0] - 1) < 0.002);
    CHECK(std::abs(peak[m] / peak[0] - 1) < 0.005);
  }
  // The two factor-class preconditioners of one matrix (the CHOLMOD factor and BoomerAMG): the
  // same breaking sequence to the stop, within a few bonds (the breaking order depends on the
  // last digits of near-ties).
#ifdef LPM_HAVE_HYPRE
  CHECK(std::abs(peak[3] / peak[2] - 1) < 0.002);
  CHECK(std::abs(double(broken[3]) / double(broken[2]) - 1) < 0.05);
#endif
}

namespace {
/// An interior particle (all 18 bonds present) of a small UD block, and the index of its bond
/// with lattice offset (dx, dy, dz), or the row end if it has none.
std::size_t interior_particle(const lpm::bonds::BondTable& bonds, std::size_t skip = 0) {
  std::size_t seen = 0;
  for (std::size_t i = 0; i + 1 < bonds.row_begin.size(); ++i)
    if (bonds.row_begin[i + 1] - bonds.row_begin[i] == 18 && seen++ == skip) return i;
  return bonds.row_begin.size();
}
void break_pair(lpm::bonds::BondTable& bonds, std::uint32_t b) {
  bonds.state[b] = lpm::bonds::kBroken;
  bonds.state[bonds.mate(b)] = lpm::bonds::kBroken;
}
std::int32_t offset_z(const lpm::bonds::BondTable& bonds, std::uint32_t b) {
  return lpm::bonds::kDirections[bonds.direction[b]].dz;
}
// The small cross-ply coupon both mechanism tests break bonds in by hand.
lpm::app::Model mechanism_coupon(const char* name) {
  return lpm::app::build_model(
      lpm::config::parse_scene(coupon(0.0625, 1.0, 0.5, {{0, 0.5}}, 0.001, 1).dump(), name));
}
int intact_bonds(const lpm::bonds::BondTable& bonds, std::size_t i) {
  int n = 0;
  for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
    n += bonds.state[b] == lpm::bonds::kIntact;
  return n;
}
}  // namespace

TEST_CASE(
    "a particle whose intact bonds lie in one plane is a mechanism and loses them; one bond out "
    "of the plane keeps it, both ends of a last out-of-plane bond go, supported particles stay "
    "(docs/solvers.md)") {
  auto model = mechanism_coupon("mechanisms.json");
  auto& bonds = model.bonds;
  const auto fresh = bonds.state;
  const std::size_t i = interior_particle(bonds);
  REQUIRE(i < model.particles.size());
  CHECK_FALSE(lpm::failure::is_mechanism(bonds, i));
  CHECK(lpm::failure::remove_mechanisms(bonds, model.boundary) == 0);

  // Only the bonds in the plane z = const left (4 axial + 4 diagonals): planar, a mechanism.
  std::uint32_t kept_out_of_plane = 0;
  for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
    if (offset_z(bonds, b) != 0) {
      kept_out_of_plane = b;
      break_pair(bonds, b);
    }
  REQUIRE(intact_bonds(bonds, i) == 8);
  CHECK(lpm::failure::is_mechanism(bonds, i));
  // With one out-of-plane bond restored the bonds span 3-D again.
  bonds.state[kept_out_of_plane] = bonds.state[bonds.mate(kept_out_of_plane)] = lpm::bonds::kIntact;
  CHECK_FALSE(lpm::failure::is_mechanism(bonds, i));
  break_pair(bonds, kept_out_of_plane);

  // A pair: i keeps its plane plus the axial bond to j above (or below) it, and j keeps its own
  // plane plus that same bond. Each spans 3-D only through i–j.
  std::uint32_t to_j = bonds.row_begin[i];
  while (offset_z(bonds, to_j) == 0 || lpm::bonds::kDirections[bonds.direction[to_j]].dx != 0 ||
         lpm::bonds::kDirections[bonds.direction[to_j]].dy != 0)
    ++to_j;  // the axial bond along z
  const auto j = static_cast<std::size_t>(bonds.neighbour[to_j]);
  bonds.state[to_j] = bonds.state[bonds.mate(to_j)] = lpm::bonds::kIntact;  // i: 8 planar + i–j
  CHECK_FALSE(lpm::failure::is_mechanism(bonds, i));
  REQUIRE_FALSE(lpm::loading::has_prescribed_dof(model.boundary, j));
  for (std::uint32_t b = bonds.row_begin[j]; b < bonds.row_begin[j + 1]; ++b)
    if (offset_z(bonds, b) != 0 && static_cast<std::size_t>(bonds.neighbour[b]) != i)
      break_pair(bonds, b);
  CHECK_FALSE(lpm::failure::is_mechanism(bonds, j));  // i–j is out of j's plane
  // i's only out-of-plane bond is i–j, j's is j–i: neither is planar; nothing to remove.
  CHECK(lpm::failure::remove_mechanisms(bonds, model.boundary) == 0);
  // Breaking i–j makes both planar at once (it was the last out-of-plane bond of each).
  break_pair(bonds, to_j);
  CHECK(lpm::failure::is_mechanism(bonds, i));
  CHECK(lpm::failure::is_mechanism(bonds, j));
  const int before_i = intact_bonds(bonds, i), before_j = intact_bonds(bonds, j);
  const auto removed = lpm::failure::remove_mechanisms(bonds, model.boundary);
  CHECK(intact_bonds(bonds, i) == 0);
  CHECK(intact_bonds(bonds, j) == 0);
  CHECK(removed >= before_i + before_j - 1);  // they may share a planar bond
  for (std::uint32_t b = 0; b < bonds.num_bond_ends(); ++b)
    CHECK(bonds.state[b] == bonds.state[bonds.mate(b)]);
  // No other particle became planar-and-kept: a second call has nothing to do.
  CHECK(lpm::failure::remove_mechanisms(bonds, model.boundary) == 0);

  // A cascade: i keeps only its bonds in the plane x = const (i–j among them), j its plane
  // z = const plus i–j. Round 1 removes i (planar), which takes i–j, so round 2 removes j.
  bonds.state = fresh;
  for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
    if (lpm::bonds::kDirections[bonds.direction[b]].dx != 0) break_pair(bonds, b);
  for (std::uint32_t b = bonds.row_begin[j]; b < bonds.row_begin[j + 1]; ++b)
    if (offset_z(bonds, b) != 0 && static_cast<std::size_t>(bonds.neighbour[b]) != i)
      break_pair(bonds, b);
  REQUIRE(lpm::failure::is_mechanism(bonds, i));
  REQUIRE_FALSE(lpm::failure::is_mechanism(bonds, j));
  lpm::failure::remove_mechanisms(bonds, model.boundary);
  CHECK(intact_bonds(bonds, i) == 0);
  CHECK(intact_bonds(bonds, j) == 0);

  // A supported particle (prescribed DOF) is never removed, even when planar.
  bonds.state = fresh;
  std::size_t s = 0;
  while (!lpm::loading::has_prescribed_dof(model.boundary, s)) ++s;
  for (std::uint32_t b = bonds.row_begin[s]; b < bonds.row_begin[s + 1]; ++b)
    if (offset_z(bonds, b) != 0) break_pair(bonds, b);
  REQUIRE(lpm::failure::is_mechanism(bonds, s));
  lpm::failure::remove_mechanisms(bonds, model.boundary);
  CHECK(intact_bonds(bonds, s) > 0);
}

TEST_CASE(
    "a pair of particles that can translate together without stretching a bond is a cluster "
    "mechanism: the per-particle rule keeps it, the cluster rule removes it; rigid windows "
    "and unchanged bonds find nothing (docs/solvers.md)") {
  auto model = mechanism_coupon("cluster_mechanisms.json");
  auto& bonds = model.bonds;
  const auto fresh = bonds.state;
  const std::size_t n = model.particles.size();
  // Intact lattice: no window anywhere moves (edge and corner particles are weak but rigid).
  std::vector<std::size_t> found;
  for (std::size_t p = 0; p < n; ++p)
    lpm::failure::cluster_mechanism(bonds, model.boundary, p, found);
  CHECK(found.empty());

  // i keeps its plane z = const plus the axial bond to j above it; j keeps its own plane plus
  // that bond. Each spans 3-D through i–j, but together they slide along z.
  const std::size_t i = interior_particle(bonds);
  REQUIRE(i < n);
  std::uint32_t to_j = bonds.row_begin[i];
  while (offset_z(bonds, to_j) != 1 || lpm::bonds::kDirections[bonds.direction[to_j]].dx != 0 ||
         lpm::bonds::kDirections[bonds.direction[to_j]].dy != 0)
    ++to_j;
  const auto j = static_cast<std::size_t>(bonds.neighbour[to_j]);
  REQUIRE_FALSE(lpm::loading::has_prescribed_dof(model.boundary, j));
  for (const std::size_t p : {i, j})
    for (std::uint32_t b = bonds.row_begin[p]; b < bonds.row_begin[p + 1]; ++b)
      if (offset_z(bonds, b) != 0 && b != to_j && b != bonds.mate(to_j)) break_pair(bonds, b);
  REQUIRE(intact_bonds(bonds, i) == 9);
  REQUIRE(intact_bonds(bonds, j) == 9);
  CHECK_FALSE(lpm::failure::is_mechanism(bonds, i));
  CHECK_FALSE(lpm::failure::is_mechanism(bonds, j));
  found.clear();
  CHECK(lpm::failure::cluster_mechanism(bonds, model.boundary, i, found) == 2);
  CHECK(found == std::vector<std::size_t>{std::min(i, j), std::max(i, j)});
  // Seeded from j the same pair; a second call adds nothing.
  CHECK(lpm::failure::cluster_mechanism(bonds, model.boundary, j, found) == 0);

  // Restoring one out-of-plane bond of j to a third particle makes the window rigid.
  std::uint32_t restore = bonds.row_begin[j];
  while (offset_z(bonds, restore) == 0 || restore == bonds.mate(to_j)) ++restore;
  bonds.state[restore] = bonds.state[bonds.mate(restore)] = lpm::bonds::kIntact;
  found.clear();
  CHECK(lpm::failure::cluster_mechanism(bonds, model.boundary, i, found) == 0);
  break_pair(bonds, restore);

  // Nothing changed since `state_before`: no seeds, nothing removed (the rule looks where bonds
  // broke). From the intact lattice: the per-particle rule keeps the pair, the cluster rule
  // breaks all 17 of its bonds (16 to the outside and i–j): both loose.
  auto before_removal = bonds.state;
  CHECK(lpm::failure::remove_mechanisms(bonds, model.boundary, before_removal) == 0);
  CHECK(lpm::failure::remove_mechanisms(bonds, model.boundary) == 0);
  CHECK(lpm::failure::remove_mechanisms(bonds, model.boundary, fresh) == 17);
  CHECK(intact_bonds(bonds, i) == 0);
  CHECK(intact_bonds(bonds, j) == 0);
  const auto detached = lpm::failure::detached_particles(bonds, model.boundary, n);
  CHECK(detached[i] == 1);
  CHECK(detached[j] == 1);
  std::size_t loose = 0;
  for (const auto d : detached) loose += d;
  CHECK(loose == 2);
  for (std::uint32_t b = 0; b < bonds.num_bond_ends(); ++b)
    CHECK(bonds.state[b] == bonds.state[bonds.mate(b)]);
}
