// End-to-end checkpoint/restart (docs/cli.md: SIGINT/SIGTERM, --restart, checkpoint.h5, vtk/): the
// lpm-dr binary is interrupted by signals (SIGTERM, SIGINT, SIGKILL), resumed with --restart, and
// the finished run must be bitwise identical to an uninterrupted one (history.csv without the
// wall_seconds column, summary.json without wall_seconds, final state, the .vtu files); damaged
// and foreign checkpoints are refused with exit 2.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "../support/cli.hpp"
#include "../support/files.hpp"
#include "../support/scenes.hpp"
#include "lpm/app/model.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/output/checkpoint.hpp"
#include "lpm/output/snapshot.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

fs::path scratch(const std::string& name) {
  return lpm::test::scratch_dir("restart", name);
}

using lpm::test::slurp;

using Run = lpm::test::CliRun;
using lpm::test::quote;
constexpr auto& run = lpm::test::run_cli;

/// Start lpm-dr in the background (stdout/stderr to files in `log_dir`).
pid_t spawn(const std::vector<std::string>& args, const fs::path& log_dir) {
  const auto out = (log_dir / "spawn_stdout.txt").string(),
             err = (log_dir / "spawn_stderr.txt").string();
  std::vector<std::string> argv_s{LPM_BINARY};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Exit code, or 128 + signal number for a process killed by a signal.
int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

/// Poll until `ready()` or the child has exited (then returns false and stores its exit code).
bool wait_until(pid_t pid, const std::function<bool()>& ready, int& exit_code,
                std::chrono::seconds limit = 120s) {
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < limit) {
    if (ready()) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return false;
    }
    std::this_thread::sleep_for(5ms);
  }
  ::kill(pid, SIGKILL);
  exit_code = wait_for(pid);
  return false;
}

std::vector<std::vector<std::string>> csv_rows(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream c(line);
    std::string cell;
    while (std::getline(c, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

/// history.csv without its last column (wall_seconds).
std::string strip_wall(const std::string& csv) {
  std::stringstream in(csv), out;
  std::string line;
  while (std::getline(in, line)) {
    REQUIRE(line.size() > 0);
    out << line.substr(0, line.rfind(',')) << "\n";
  }
  return out.str();
}

nlohmann::json summary_without(const fs::path& file, std::initializer_list<const char*> keys) {
  auto j = nlohmann::json::parse(slurp(file));
  for (const char* k : keys) j.erase(k);
  return j;
}

/// Largest broken_bonds over the rows of a history.csv (0 if none or unreadable).
long max_broken(const fs::path& history) {
  const auto rows = csv_rows(slurp(history));
  if (rows.size() < 2) return 0;
  const auto& header = rows[0];
  const auto col = std::find(header.begin(), header.end(), "broken_bonds") - header.begin();
  long best = 0;
  for (std::size_t r = 1; r < rows.size(); ++r)
    if (static_cast<std::size_t>(col) < rows[r].size())
      best = std::max(best, std::stol(rows[r][col]));
  return best;
}

// Rows of a history whose relative residual is above `tolerance`.
long rows_above(const fs::path& history, double tolerance) {
  const auto rows = csv_rows(slurp(history));
  if (rows.size() < 2) return 0;
  const auto col = std::find(rows[0].begin(), rows[0].end(), "residual") - rows[0].begin();
  long count = 0;
  for (std::size_t r = 1; r < rows.size(); ++r)
    if (static_cast<std::size_t>(col) < rows[r].size())
      count += std::stod(rows[r][col]) > tolerance;
  return count;
}

std::size_t history_rows(const fs::path& history) {
  const auto rows = csv_rows(slurp(history));
  return rows.empty() ? 0 : rows.size() - 1;
}

std::vector<fs::path> temporaries_in(const fs::path& dir) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) found.push_back(e.path());
  return found;
}

// A notched [0/90] IM7 coupon (640 particles) whose bonds break in increments 4 and 5 of 5: bonds
// break before and after any restart point late in the run.
std::string notched_coupon(const std::string& solver = "") {
  return lpm::test::notched_cross_ply("0.012", 5, solver + R"(
  "failure": {"enabled": true},
  "output": {"vtk_every": 1, "checkpoint_every": 1, "broken_bonds": true,
             "fields": ["displacement", "damage", "damage_by_family", "ply", "stress"]})");
}

// An unloaded isotropic block of 20 000 particles: every increment converges at once, so the run
// time is dominated by writing its 1.3 MB checkpoint after every increment.
std::string unloaded_block(int increments, const std::string& e1 = "1000") {
  return R"({
  "title": "unloaded block",
  "units": "mm-N-MPa",
  "lattice": {"radius": 0.5},
  "materials": {"iso": {"E1": )" +
         e1 + R"(, "E2": 1000, "E3": 1000, "G12": 400, "G13": 400, "G23": 400,
                        "nu12": 0.25, "nu13": 0.25, "nu23": 0.25}},
  "laminate": {"plies": [{"material": "iso", "angle": 0, "thickness": 20}]},
  "specimen": {"length": 40, "width": 25},
  "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]}],
  "loading": {"increments": )" +
         std::to_string(increments) + R"(},
  "output": {"vtk_every": 0, "checkpoint_every": 1}
})";
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

/// The two runs' outputs agree bit for bit (wall time and thread count aside).
void check_identical(const fs::path& ref, const fs::path& resumed,
                     std::initializer_list<const char*> also_ignore = {}) {
  CHECK(strip_wall(slurp(ref / "history.csv")) == strip_wall(slurp(resumed / "history.csv")));
  // preconditioner_builds: a resumed run counts its own factorisations.
  auto a =
      summary_without(ref / "summary.json", {"wall_seconds", "threads", "preconditioner_builds"});
  auto b = summary_without(resumed / "summary.json",
                           {"wall_seconds", "threads", "preconditioner_builds"});
  for (const char* k : also_ignore) {
    a.erase(k);
    b.erase(k);
  }
  CHECK(a.dump(1) == b.dump(1));
  CHECK(b["completed"] == true);
  // Final state: the checkpoints written at the end hold the same displacement and bond states.
  const auto x = lpm::output::read_checkpoint(ref / "checkpoint.h5");
  const auto y = lpm::output::read_checkpoint(resumed / "checkpoint.h5");
  CHECK(x.state.increment == y.state.increment);
  CHECK(x.state.lambda == y.state.lambda);
  CHECK(x.state.displacement == y.state.displacement);
  CHECK(x.state.displacement_before == y.state.displacement_before);
  CHECK(x.state.total_iterations == y.state.total_iterations);
  CHECK(x.bond_state == y.bond_state);
}

/// Every snapshot of the reference run exists, byte for byte, in the resumed run, and the .pvd
/// lists them all.
void check_same_snapshots(const fs::path& ref, const fs::path& resumed, int increments) {
  for (int k = 1; k <= increments; ++k) {
    const auto name = lpm::output::snapshot_file_name(k);
    INFO(name);
    REQUIRE(fs::exists(resumed / "vtk" / name));
    CHECK(slurp(ref / "vtk" / name) == slurp(resumed / "vtk" / name));
  }
  CHECK(slurp(ref / "vtk" / "series.pvd") == slurp(resumed / "vtk" / "series.pvd"));
}

/// SIGTERM a run once bonds have broken, resume it, compare with an uninterrupted run.
/// Returns the rows of the uninterrupted run's history above the default tolerance (1e-6).
/// `at_stop` sees the checkpoint the signal left, `ref_summary` the uninterrupted run's summary.
long sigterm_and_resume(
    int threads, const std::string& solver = "",
    const std::function<void(const lpm::output::Checkpoint&)>& at_stop = {},
    const std::function<void(const nlohmann::json&, const fs::path&)>& ref_summary = {},
    std::size_t stop_after_rows = 0) {
  const auto dir = scratch("sigterm" + std::to_string(threads) +
                           (solver.empty()                                          ? ""
                            : solver.find("newton-amg") != std::string::npos        ? "a"
                            : solver.find("cascade_tolerance") != std::string::npos ? "fc"
                                                                                    : "f"));
  const auto config = dir / "coupon.json";
  write(config, notched_coupon(solver));
  const std::string t = std::to_string(threads);
  const auto ref = dir / "ref", cut = dir / "cut";
  const auto r = run(
      "--quiet --threads " + t + " --config " + quote(config) + " --output " + quote(ref.string()),
      dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const long final_broken = max_broken(ref / "history.csv");
  REQUIRE(final_broken > 0);
  const long loose_rows = rows_above(ref / "history.csv", 1e-6);
  if (ref_summary) ref_summary(nlohmann::json::parse(slurp(ref / "summary.json")), ref);

  // Triggers, latest first: bonds have broken (so they break before and after the restart
  // point); if the run finished before the signal arrived, retry with an earlier trigger.
  std::vector<std::function<bool()>> triggers{
      [&] { return max_broken(cut / "history.csv") > 0; },
      [&] { return history_rows(cut / "history.csv") >= 3; },
      [&] { return fs::exists(cut / "checkpoint.h5"); },
  };
  if (stop_after_rows > 0)
    triggers.insert(triggers.begin(),
                    [&] { return history_rows(cut / "history.csv") >= stop_after_rows; });
  int code = -1;
  for (const auto& trigger : triggers) {
    fs::remove_all(cut);
    const pid_t pid = spawn(
        {"--quiet", "--threads", t, "--config", config.string(), "--output", cut.string()}, dir);
    if (wait_until(pid, trigger, code)) {
      ::kill(pid, SIGTERM);
      code = wait_for(pid);
    }
    if (code == 143) break;
  }
  INFO(slurp(dir / "spawn_stderr.txt"));
  REQUIRE(code == 143);
  REQUIRE(fs::exists(cut / "checkpoint.h5"));
  const auto stopped = lpm::output::read_checkpoint(cut / "checkpoint.h5");
  const auto summary_at_stop = nlohmann::json::parse(slurp(cut / "summary.json"));
  CHECK(summary_at_stop["completed"] == false);
  const long broken_at_stop =
      stopped.state.history.empty() ? 0 : stopped.state.history.back().broken_bonds;
  MESSAGE("threads " << threads << ": stopped at increment " << stopped.state.increment
                     << ", load factor " << stopped.state.lambda << ", "
                     << stopped.state.history.size() << " rows, " << broken_at_stop << " of "
                     << final_broken << " bonds broken");
  if (at_stop) at_stop(stopped);

  const auto resumed =
      run("--threads " + t + " --config " + quote(config) + " --output " + quote(cut.string()) +
              " --restart " + quote((cut / "checkpoint.h5").string()),
          dir);
  INFO(resumed.err);
  REQUIRE(resumed.exit_code == 0);
  CHECK(resumed.err.find("resuming from") != std::string::npos);
  check_identical(ref, cut);
  check_same_snapshots(ref, cut, 5);
  CHECK(temporaries_in(cut).empty());
  fs::remove_all(dir);
  return loose_rows;
}

// Expected point data of a snapshot, from a checkpoint of the same state (positions, displacement,
// ply and damage computed here; stress and the damage groups by the engine's functions).
nlohmann::json expected_snapshot(lpm::app::Model& model, const lpm::output::Checkpoint& c,
                                 double time) {
  std::copy(c.bond_state.begin(), c.bond_state.end(), model.bonds.state.begin());
  const auto& u = c.state.displacement;
  const std::size_t n = model.particles.size();
  std::vector<double> points(3 * n), damage(n, 0.0);
  std::vector<std::int32_t> lines;
  for (std::size_t k = 0; k < 3 * n; ++k) points[k] = model.particles.position[k] + u[k];
  for (std::size_t i = 0; i < n; ++i) {
    const auto begin = model.bonds.row_begin[i], end = model.bonds.row_begin[i + 1];
    int broken = 0;
    for (auto b = begin; b < end; ++b) {
      broken += c.bond_state[b] != 0;
      if (c.bond_state[b] != 0 && static_cast<std::size_t>(model.bonds.neighbour[b]) > i) {
        lines.push_back(static_cast<std::int32_t>(i));
        lines.push_back(model.bonds.neighbour[b]);
      }
    }
    if (end > begin) damage[i] = static_cast<double>(broken) / (end - begin);
  }
  nlohmann::json e;
  e["num_points"] = n;
  e["time"] = time;
  e["points"] = points;
  e["lines"] = lines;
  auto& pd = e["point_data"];
  pd["displacement"] = {{"type", "Float64"}, {"components", 3}, {"values", u}};
  pd["damage"] = {{"type", "Float64"}, {"components", 1}, {"values", damage}};
  pd["ply"] = {{"type", "UInt8"}, {"components", 1}, {"values", model.particles.ply}};
  pd["stress"] = {
      {"type", "Float64"},
      {"components", 6},
      {"values", lpm::output::stress_vtk_order(lpm::app::model_parts(model), u, nullptr)}};
  const auto fam = lpm::output::damage_by_family(lpm::app::model_parts(model));
  const char* names[4] = {"damage_fibre", "damage_matrix", "damage_shear", "damage_interface"};
  for (std::size_t g = 0; g < 4; ++g)
    pd[names[g]] = {
        {"type", "Float64"},
        {"components", 1},
        {"values", std::vector<double>(fam.begin() + static_cast<std::ptrdiff_t>(g * n),
                                       fam.begin() + static_cast<std::ptrdiff_t>((g + 1) * n))}};
  return e;
}

int read_vtu(const fs::path& file, const nlohmann::json& expected) {
  const auto expected_path = fs::path(file).concat(".expected.json");
  write(expected_path, expected.dump());
  const auto script = fs::path(LPM_SOURCE_DIR) / "tests" / "output" / "read_vtu.py";
  const std::string cmd = "/usr/bin/python3 " + quote(script.string()) + " --reader vtk " +
                          quote(file.string()) + " " + quote(expected_path.string());
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool have_vtk() {
  return std::system("/usr/bin/python3 -c 'import vtk' >/dev/null 2>&1") == 0;
}

}  // namespace

TEST_CASE(
    "restart: SIGTERM mid-run, exit 143 with a checkpoint, --restart ends bitwise identical (1 "
    "thread)") {
  sigterm_and_resume(1);
}

TEST_CASE(
    "restart: SIGTERM mid-run, exit 143 with a checkpoint, --restart ends bitwise identical (2 "
    "threads)") {
  sigterm_and_resume(2);
}

TEST_CASE(
    "restart: newton-factor (a sparse factor kept across rows), SIGTERM mid-run, --restart ends "
    "bitwise identical") {
  // The factor in use at the start of a step is that of the step's bond states, whether it was
  // kept from earlier steps or computed after the restart (solver/newton.cpp).
  sigterm_and_resume(2, R"( "solver": {"method": "newton-factor"},)");
}

TEST_CASE(
    "restart: cascade rows relaxed to solver.cascade_tolerance, each cascade ended at the full "
    "tolerance, SIGTERM mid-run, --restart ends bitwise identical") {
  // A cascade's loose rows and the relaxation that ends it happen inside one step; a checkpoint
  // holds the state after an accepted step, at the full tolerance.
  CHECK(sigterm_and_resume(
            2, R"( "solver": {"method": "newton-factor", "cascade_tolerance": 1e-3},)") > 0);
}

TEST_CASE(
    "restart: newton-factor keeps its factor across load steps (fewer factorisations than damaged "
    "step starts), and a run stopped with a kept factor resumes bitwise identical") {
  // The notched coupon breaks bonds in increments 4 and 5, in 13 (sub-)steps that start damaged.
  // Refactoring at every such step start (the policy before the basis was stored) costs at least
  // 1 + 13 factorisations; kept across steps, the intact lattice's factor, the one of the first
  // damaged step start, and those of CG solves that needed many iterations.
  const auto count = [](const nlohmann::json& summary, const fs::path& ref) {
    std::ifstream in(ref / "history.csv");
    const auto cells_of = [](const std::string& line) {
      std::vector<std::string> cells;
      std::stringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
      return cells;
    };
    std::string line;
    std::getline(in, line);
    const auto header = cells_of(line);
    const auto column = [&](const char* name) {
      return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) -
                                      header.begin());
    };
    const auto broken = column("broken_bonds"), in_row = column("bonds_broken_in_row");
    long damaged_steps = 0;  // rows that start a (sub-)step of a damaged lattice
    while (std::getline(in, line)) {
      const auto cells = cells_of(line);
      if (std::stol(cells.at(in_row)) == 0 && std::stol(cells.at(broken)) > 0) ++damaged_steps;
    }
    const long builds = summary.at("preconditioner_builds").get<long>();
    MESSAGE("factorisations " << builds << ", damaged step starts " << damaged_steps);
    CHECK(damaged_steps >= 5);
    CHECK(builds >= 2);  // the intact factor, then one of the damaged lattice
    CHECK(builds < 1 + damaged_steps);
  };
  // A checkpoint after a damaged step holds the basis of a factor kept from an earlier state,
  // not of the state it stores: the resumed run must factor that basis to repeat the arithmetic.
  const auto kept = [](const lpm::output::Checkpoint& c) {
    const auto& basis = c.state.preconditioner;
    CHECK(basis.kind != lpm::solver::PreconditionerBasis::none);
    // Stopped in increment 5 (the usual case): its steps start damaged and keep a factor.
    if (c.state.increment == 5) CHECK(basis.kind == lpm::solver::PreconditionerBasis::damaged);
    if (basis.kind == lpm::solver::PreconditionerBasis::damaged) {
      CHECK(basis.displacement.size() == c.state.displacement.size());
      CHECK(basis.displacement != c.state.displacement);
      CHECK(basis.bond_state.size() == c.bond_state.size());
    }
    MESSAGE("basis at the stop: kind " << int(basis.kind));
  };
  // Stopped once increment 4 (12 rows) is done: in increment 5, whose steps keep the factor of
  // the first damaged step start (in increment 4).
  sigterm_and_resume(1, R"( "solver": {"method": "newton-factor"},)", kept, count, 12);
}

#ifdef LPM_HAVE_HYPRE
TEST_CASE(
    "restart: newton-amg (a BoomerAMG hierarchy kept across rows), SIGTERM mid-run, --restart ends "
    "bitwise identical") {
  // As for the factor: the hierarchy in use at the start of a step is that of the step's bond
  // states (solver/amg_preconditioner.hpp), kept or set up after the restart.
  sigterm_and_resume(2, R"( "solver": {"method": "newton-amg"},)");
}
#endif

TEST_CASE(
    "restart: from the checkpoint kept after increment 4, with output and iteration-limit edits, "
    "VTK read back") {
  const auto dir = scratch("kept");
  const auto config = dir / "coupon.json";
  write(config, notched_coupon());
  const auto ref = dir / "ref", again = dir / "again";
  const auto r = run("--quiet --keep-checkpoints --threads 1 --config " + quote(config) +
                         " --output " + quote(ref.string()),
                     dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("checkpoints: 5 written") != std::string::npos);
  CHECK(r.out.find("vtk: 5 snapshot(s)") != std::string::npos);
  for (int k = 1; k <= 5; ++k)
    CHECK(fs::exists(ref / ("checkpoint_00000" + std::to_string(k) + ".h5")));
  const auto kept = lpm::output::read_checkpoint(ref / "checkpoint_000004.h5");
  REQUIRE(kept.state.increment == 5);
  const long broken_at_4 = kept.state.history.back().broken_bonds;
  const long final_broken = max_broken(ref / "history.csv");
  CHECK(broken_at_4 > 0);
  CHECK(final_broken > broken_at_4);
  CHECK(kept.vtk_entries.size() == 4);

  // Resume in another directory that holds the earlier snapshots, from an edited config that only
  // changes what may change: solver.max_iterations and output.directory.
  fs::create_directories(again / "vtk");
  for (int k = 1; k <= 4; ++k)
    fs::copy_file(ref / "vtk" / lpm::output::snapshot_file_name(k),
                  again / "vtk" / lpm::output::snapshot_file_name(k));
  auto text = notched_coupon(R"( "solver": {"max_iterations": 300000},)");
  text.replace(text.find("\"output\": {"), 11,
               "\"output\": {\"directory\": \"" + again.string() + "\", ");
  const auto edited = dir / "edited" / "coupon.json";
  fs::create_directories(edited.parent_path());
  write(edited, text);
  const auto resumed = run("--quiet --threads 2 --config " + quote(edited) + " --restart " +
                               quote((ref / "checkpoint_000004.h5").string()),
                           dir);
  INFO(resumed.err);
  REQUIRE(resumed.exit_code == 0);
  check_identical(ref, again, {"config"});
  check_same_snapshots(ref, again, 5);

  // The snapshots hold the engine's state: compare with the kept checkpoints, read by VTK itself.
  if (!have_vtk()) {
    MESSAGE("/usr/bin/python3 cannot import vtk (python3-vtk9): independent VTK read-back skipped");
  } else {
    auto model = lpm::app::build_model(lpm::config::load_scene(config));
    for (int k : {1, 4, 5}) {
      const auto c =
          lpm::output::read_checkpoint(ref / ("checkpoint_00000" + std::to_string(k) + ".h5"));
      INFO("snapshot " << k);
      CHECK(read_vtu(again / "vtk" / lpm::output::snapshot_file_name(k),
                     expected_snapshot(model, c, k)) == 0);
    }
    nlohmann::json series;
    for (int k = 1; k <= 5; ++k)
      series["entries"].push_back({k, lpm::output::snapshot_file_name(k)});
    CHECK(read_vtu(again / "vtk" / "series.pvd", series) == 0);
  }

  // A run that fails (RunError, exit 1) checkpoints its last good state; raising the limit and
  // resuming from it ends like the uninterrupted run. The limit: just above every relaxation of
  // increments 2-3, below one of increments 4-5; no periodic checkpoints, so the failure
  // checkpoint is the one the failing process kept in memory.
  {
    const auto rows = csv_rows(slurp(ref / "history.csv"));
    const auto col = std::find(rows[0].begin(), rows[0].end(), "iterations") - rows[0].begin();
    long early = 0, late = 0;
    for (std::size_t k = 1; k < rows.size(); ++k) {
      const long inc = std::stol(rows[k][0]), it = std::stol(rows[k][col]);
      if (inc == 2 || inc == 3) early = std::max(early, it);
      if (inc >= 4) late = std::max(late, it);
    }
    if (late <= early + 1) {
      MESSAGE(
          "no relaxation of increments 4-5 needs more iterations than those of 2-3: RunError case "
          "skipped");
    } else {
      auto limited =
          notched_coupon(R"( "solver": {"max_iterations": )" + std::to_string(early + 1) + "},");
      limited.replace(limited.find("\"checkpoint_every\": 1"), 21, "\"checkpoint_every\": 0");
      const auto failing = dir / "failing";
      const auto limited_config = failing / "coupon.json";
      fs::create_directories(failing);
      write(limited_config, limited);
      const auto f =
          run("--quiet --config " + quote(limited_config) + " --output " + quote(failing.string()) +
                  " --restart " + quote((ref / "checkpoint_000001.h5").string()),
              dir);
      INFO(f.err);
      CHECK(f.exit_code == 1);
      CHECK(f.err.find("did not converge") != std::string::npos);
      CHECK(f.err.find("the last good state (after increment 3") != std::string::npos);
      const auto c = lpm::output::read_checkpoint(failing / "checkpoint.h5");
      CHECK(c.state.increment == 4);
      const auto at_3 = lpm::output::read_checkpoint(ref / "checkpoint_000003.h5");
      CHECK(c.state.displacement == at_3.state.displacement);
      CHECK(c.bond_state == at_3.bond_state);
      CHECK(c.state.history.size() == at_3.state.history.size());
      const auto fixed =
          run("--quiet --config " + quote(config) + " --output " + quote(failing.string()) +
                  " --restart " + quote((failing / "checkpoint.h5").string()),
              dir);
      INFO(fixed.err);
      CHECK(fixed.exit_code == 0);
      CHECK(strip_wall(slurp(ref / "history.csv")) == strip_wall(slurp(failing / "history.csv")));
    }
  }

  // A checkpoint after the last increment resumes to the same end (nothing left to do).
  const auto done = dir / "done";
  const auto finished =
      run("--quiet --config " + quote(config) + " --output " + quote(done.string()) +
              " --restart " + quote((ref / "checkpoint.h5").string()),
          dir);
  REQUIRE(finished.exit_code == 0);
  CHECK(strip_wall(slurp(ref / "history.csv")) == strip_wall(slurp(done / "history.csv")));
  fs::remove_all(dir);
}

TEST_CASE(
    "restart: above the parallel threshold (8 736 particles), 1 thread uninterrupted = 2 threads "
    "resumed") {
  const auto dir = scratch("parallel");
  const auto config = dir / "block.json";
  write(config, R"({
  "title": "isotropic block with a hole", "units": "mm-N-MPa", "lattice": {"radius": 0.5},
  "materials": {"iso": {"E1": 1000, "E2": 1000, "E3": 1000, "G12": 400, "G13": 400, "G23": 400,
                        "nu12": 0.25, "nu13": 0.25, "nu23": 0.25}},
  "laminate": {"plies": [{"material": "iso", "angle": 0, "thickness": 7}, {"material": "iso", "angle": 90, "thickness": 7},
                         {"material": "iso", "angle": 0, "thickness": 7}]},
  "specimen": {"length": 21, "width": 21, "cutouts": [{"type": "hole", "center": [10.5, 10.5], "radius": 3}]},
  "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
               {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.05}}],
  "loading": {"increments": 2},
  "output": {"vtk_every": 1, "checkpoint_every": 1}
})");
  const auto ref = dir / "ref", again = dir / "again";
  const auto r = run("--quiet --keep-checkpoints --threads 1 --config " + quote(config) +
                         " --output " + quote(ref.string()),
                     dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(nlohmann::json::parse(slurp(ref / "summary.json"))["particles"] == 8736);
  fs::create_directories(again / "vtk");
  fs::copy_file(ref / "vtk" / lpm::output::snapshot_file_name(1),
                again / "vtk" / lpm::output::snapshot_file_name(1));
  const auto resumed =
      run("--quiet --threads 2 --config " + quote(config) + " --output " + quote(again.string()) +
              " --restart " + quote((ref / "checkpoint_000001.h5").string()),
          dir);
  INFO(resumed.err);
  REQUIRE(resumed.exit_code == 0);
  check_identical(ref, again);
  check_same_snapshots(ref, again, 2);
  fs::remove_all(dir);
}

TEST_CASE(
    "restart: SIGKILL at random times, also while a checkpoint is being written, leaves a loadable "
    "checkpoint") {
  const auto dir = scratch("sigkill");
  const auto config = dir / "block.json";
  // Long enough (each unloaded increment takes milliseconds) that the random kill lands before the
  // end.
  constexpr int kIncrements = 300;
  write(config, unloaded_block(kIncrements));
  const auto out = dir / "out";
  std::mt19937 rng(std::random_device{}());
  std::uniform_int_distribution<int> delay_ms(0, 1500);
  int kills = 0, mid_write = 0;
  std::string restart;  // empty for the first run
  for (int round = 0; round < 6 && (kills < 2 || mid_write == 0); ++round) {
    std::vector<std::string> args{"--quiet",       "--threads", "2",         "--config",
                                  config.string(), "--output",  out.string()};
    if (!restart.empty()) args.insert(args.end(), {"--restart", restart});
    const auto before = fs::exists(out / "checkpoint.h5")
                            ? fs::last_write_time(out / "checkpoint.h5")
                            : fs::file_time_type::min();
    const pid_t pid = spawn(args, dir);
    int code = -1;
    // After this process's first checkpoint, at a random moment.
    const bool alive = wait_until(
        pid,
        [&] {
          return fs::exists(out / "checkpoint.h5") &&
                 fs::last_write_time(out / "checkpoint.h5") != before;
        },
        code);
    if (!alive) break;  // finished (or failed) first
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    ::kill(pid, SIGKILL);
    code = wait_for(pid);
    if (code == 0) break;  // finished just before the kill
    REQUIRE(code == 128 + SIGKILL);
    ++kills;
    bool in_write = false;  // the killed writer's temporary is still there
    for (const auto& p : temporaries_in(out))
      in_write = in_write || p.filename().string().rfind("checkpoint.h5.tmp.", 0) == 0;
    mid_write += in_write;
    // The checkpoint on disk is complete and belongs to the scene.
    const auto v = run("--validate --config " + quote(config) + " --restart " +
                           quote((out / "checkpoint.h5").string()),
                       dir);
    INFO(v.out << v.err);
    CHECK(v.exit_code == 0);
    CHECK(v.out.find("ok: checkpoint") != std::string::npos);
    CHECK_NOTHROW((void)lpm::output::read_checkpoint(out / "checkpoint.h5"));
    restart = (dir / "resume.h5").string();
    fs::copy_file(out / "checkpoint.h5", restart, fs::copy_options::overwrite_existing);
  }
  MESSAGE(kills << " SIGKILLs, " << mid_write << " of them while a checkpoint was being written");
  CHECK(kills >= 1);
  // The last checkpoint resumes to the end; the killed writers' temporaries are cleaned up.
  const auto last = run("--quiet --config " + quote(config) + " --output " + quote(out.string()) +
                            (restart.empty() ? "" : " --restart " + quote(restart)),
                        dir);
  INFO(last.err);
  CHECK(last.exit_code == 0);
  CHECK(history_rows(out / "history.csv") == kIncrements);
  CHECK(temporaries_in(out).empty());
  fs::remove_all(dir);
}

TEST_CASE("restart: SIGINT exits 130 with a checkpoint") {
  const auto dir = scratch("sigint");
  const auto config = dir / "block.json";
  write(config, unloaded_block(200));
  const auto out = dir / "out";
  const pid_t pid =
      spawn({"--threads", "1", "--config", config.string(), "--output", out.string()}, dir);
  int code = -1;
  if (wait_until(
          pid, [&] { return history_rows(out / "history.csv") >= 2; }, code)) {
    ::kill(pid, SIGINT);
    code = wait_for(pid);
  }
  CHECK(code == 130);
  CHECK(slurp(dir / "spawn_stderr.txt").find("checkpoint written") != std::string::npos);
  const auto c = lpm::output::read_checkpoint(out / "checkpoint.h5");
  CHECK(c.state.increment >= 3);
  CHECK(c.state.history.size() == static_cast<std::size_t>(c.state.increment - 1));
  fs::remove_all(dir);
}

TEST_CASE(
    "restart: corrupted, truncated, foreign and edited checkpoints are refused with exit 2 saying "
    "which") {
  const auto dir = scratch("refuse");
  const auto config = dir / "block.json";
  write(config, unloaded_block(2));
  const auto out = dir / "out";
  REQUIRE(run("--quiet --config " + quote(config) + " --output " + quote(out.string()), dir)
              .exit_code == 0);
  const auto good = out / "checkpoint.h5";
  const std::string bytes = slurp(good);
  REQUIRE(bytes.size() > 100000);
  auto restart = [&](const fs::path& cfg, const fs::path& checkpoint) {
    return run("--quiet --config " + quote(cfg) + " --output " + quote((dir / "resumed").string()) +
                   " --restart " + quote(checkpoint.string()),
               dir);
  };
  {
    const auto r = restart(config, good);
    INFO(r.err);
    CHECK(r.exit_code == 0);
  }
  {  // bytes flipped in the middle (inside the displacement data)
    std::string damaged = bytes;
    for (std::size_t k = damaged.size() / 2; k < damaged.size() / 2 + 16; ++k)
      damaged[k] = static_cast<char>(~damaged[k]);
    write(dir / "corrupted.h5", damaged);
    const auto r = restart(config, dir / "corrupted.h5");
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("--restart:") != std::string::npos);
    CHECK((r.err.find("corrupted") != std::string::npos ||
           r.err.find("damaged") != std::string::npos));
  }
  for (std::size_t size : {bytes.size() / 2, bytes.size() - 1, std::size_t{100}, std::size_t{0}}) {
    write(dir / "truncated.h5", bytes.substr(0, size));
    const auto r = restart(config, dir / "truncated.h5");
    INFO(size << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK((r.err.find("truncated") != std::string::npos ||
           r.err.find("not an HDF5 file") != std::string::npos));
  }
  {
    const auto r = restart(config, dir / "missing.h5");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("does not exist") != std::string::npos);
  }
  {  // the same scene with an edited material
    const auto edited = dir / "edited" / "block.json";
    fs::create_directories(edited.parent_path());
    write(edited, unloaded_block(2, "1001"));
    const auto r = restart(edited, good);
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("model was edited") != std::string::npos);
    CHECK(r.err.find("materials.iso.E1 changed from 1000 to 1001") != std::string::npos);
    const auto v =
        run("--validate --config " + quote(edited) + " --restart " + quote(good.string()), dir);
    CHECK(v.exit_code == 2);
  }
  {  // another scene
    const auto other = dir / "coupon.json";
    write(other, notched_coupon());
    const auto r = restart(other, good);
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("different scene") != std::string::npos);
    CHECK(r.err.find("'unloaded block'") != std::string::npos);
  }
  {  // the number of increments defines the model, too
    const auto longer = dir / "longer" / "block.json";
    fs::create_directories(longer.parent_path());
    write(longer, unloaded_block(3));
    const auto r = restart(longer, good);
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("loading.increments changed from 2 to 3") != std::string::npos);
  }
  fs::remove_all(dir);
}
