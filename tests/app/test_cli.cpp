// End-to-end: the lpm-dr binary on small scenes (exit codes, output files, determinism).
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../support/cli.hpp"
#include "../support/files.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return lpm::test::scratch_dir("cli", name);
}

using lpm::test::slurp;

using Run = lpm::test::CliRun;
using lpm::test::quote;
constexpr auto& run = lpm::test::run_cli;

const char* kCoupon = R"({
  "title": "small cross-ply coupon",
  "units": "mm-N-MPa",
  "lattice": {"radius": 0.125},
  "materials": {"IM7": {"E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
                        "nu12": 0.32, "nu13": 0.32, "nu23": 0.30}},
  "laminate": {"plies": [{"material": "IM7", "angle": 0, "thickness": 0.5},
                         {"material": "IM7", "angle": 90, "thickness": 0.5}]},
  "specimen": {"length": 4, "width": 1},
  "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
               {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.004}},
               {"name": "middle", "region": {"box": [[1.8, 0, 0], [2.2, 1, 1]]}}],
  "loading": {"increments": 4},
  "output": {"vtk_every": 0, "checkpoint_every": 0}
})";

}  // namespace

TEST_CASE(
    "a small coupon runs: exit 0, history and summary per SPEC, identical for 1 and 2 threads") {
  const auto dir = scratch("coupon");
  std::ofstream(dir / "coupon.json") << kCoupon;
  std::string history[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const auto out = dir / ("out" + std::to_string(threads));
    const auto r = run("--config " + (dir / "coupon.json").string() + " --threads " +
                           std::to_string(threads) + " --output " + out.string(),
                       dir);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.err.find("increment 4/4") != std::string::npos);
    history[threads - 1] = slurp(out / "history.csv");
    const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
    CHECK(summary["title"] == "small cross-ply coupon");
    CHECK(summary["threads"] == threads);
    CHECK(summary["loaded_group"] == "right");
    CHECK(summary["peak_displacement"].get<double>() == doctest::Approx(0.004));
    CHECK(summary["initial_stiffness"].get<double>() > 0);
    for (const char* key : {"particles", "bonds", "version", "wall_seconds", "total_iterations",
                            "broken_bonds", "peak_load"})
      CHECK(summary.contains(key));
  }
  const auto header = history[0].substr(0, history[0].find('\n'));
  for (const char* col :
       {"increment", "load_factor", "left_fx", "right_ux", "middle_uz", "middle_fx",
        "strain_energy", "broken_bonds", "iterations", "residual", "wall_seconds"})
    CHECK(header.find(col) != std::string::npos);
  // Rows: 4 increments; everything but wall time identical across thread counts.
  auto strip_wall = [](const std::string& csv) {
    std::stringstream in(csv), out;
    std::string line;
    while (std::getline(in, line)) out << line.substr(0, line.rfind(',')) << "\n";
    return out.str();
  };
  CHECK(std::count(history[0].begin(), history[0].end(), '\n') == 5);
  CHECK(strip_wall(history[0]) == strip_wall(history[1]));
  // Reaction balance: left and right forces are equal and opposite; the monitor slice in the middle
  // carries the whole load (force from the rest of the body on it nets to ~0 in x since it is
  // pulled both ways).
  std::stringstream rows(history[0]);
  std::string line;
  std::getline(rows, line);
  std::vector<std::string> last;
  while (std::getline(rows, line)) {
    last.clear();
    std::stringstream cells(line);
    std::string c;
    while (std::getline(cells, c, ',')) last.push_back(c);
  }
  const double left_fx = std::stod(last[5]), right_fx = std::stod(last[11]);
  CHECK(right_fx > 0);
  CHECK(left_fx == doctest::Approx(-right_fx).epsilon(1e-4));
  fs::remove_all(dir);
}

TEST_CASE("--validate prints the model summary and runs nothing, --version and --help exit 0") {
  const auto dir = scratch("validate");
  std::ofstream(dir / "coupon.json") << kCoupon;
  const auto r = run("--config " + (dir / "coupon.json").string() + " --validate --output " +
                         (dir / "never").string(),
                     dir);
  CHECK(r.exit_code == 0);
  for (const char* s : {"particles", "bonds", "memory", "k1 =", "T15 =", "stability margin",
                        "left:", "ok: the scene is valid"})
    CHECK(r.out.find(s) != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "never"));
  CHECK(run("--version", dir).exit_code == 0);
  CHECK(run("--help", dir).out.find("--config") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("bad input exits with code 2 and a message") {
  const auto dir = scratch("bad");
  auto r = run("--config " + (dir / "missing.json").string(), dir);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("missing.json") != std::string::npos);
  r = run("--threads 0 --config x.json", dir);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("--threads") != std::string::npos);
  r = run("--bogus", dir);
  CHECK(r.exit_code == 2);
  std::string unstable = kCoupon;
  unstable.replace(unstable.find("\"G23\": 3500"), 11, "\"G23\": 2594");
  unstable.replace(unstable.find("\"nu23\": 0.30"), 12, "\"nu23\": 0.75");
  std::ofstream(dir / "unstable.json") << unstable;
  r = run("--config " + (dir / "unstable.json").string(), dir);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("G23 > G12/2") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("newton-amg: exit 2 naming solver.method in a build without hypre, a run with it") {
  const auto dir = scratch("amg");
  std::string scene = kCoupon;
  scene.replace(scene.find(R"("loading")"), 9, R"("solver": {"method": "newton-amg"}, "loading")");
  std::ofstream(dir / "amg.json") << scene;
  for (const char* mode : {"--validate", "--quiet"}) {
    CAPTURE(mode);
    const auto r = run("--config " + (dir / "amg.json").string() + " " + mode + " --output " +
                           (dir / "out").string(),
                       dir);
    INFO(r.err);
#ifdef LPM_HAVE_HYPRE
    CHECK(r.exit_code == 0);
    if (std::string(mode) == "--validate")
      CHECK(r.out.find("solver: newton-amg") != std::string::npos);
#else
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("solver.method") != std::string::npos);
    CHECK(r.err.find("newton-amg") != std::string::npos);
    CHECK(r.err.find("-DLPM_WITH_HYPRE=ON") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "out" / "history.csv"));
#endif
  }
  fs::remove_all(dir);
}

TEST_CASE("relaxation that cannot converge in max_iterations exits 1 with a message") {
  const auto dir = scratch("maxit");
  std::string scene = kCoupon;
  scene.replace(scene.find("\"output\""), 8, "\"solver\": {\"max_iterations\": 2}, \"output\"");
  std::ofstream(dir / "maxit.json") << scene;
  const auto r =
      run("--config " + (dir / "maxit.json").string() + " --output " + (dir / "o").string(), dir);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("did not converge in 2 iterations") != std::string::npos);
  fs::remove_all(dir);
}
