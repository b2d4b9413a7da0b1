// The run driver in the library (app/run.hpp, app/outputs.hpp), without the executable: the
// observers are called at the named points in order and count, an observer that keeps the rows
// sees exactly history.csv, the VTK and checkpoint cadence, and the last good state after a
// stop signal and after a failed step.
#include <doctest/doctest.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../support/files.hpp"
#include "../support/scenes.hpp"
#include "lpm/app/run.hpp"
#include "lpm/core/error.hpp"
#include "lpm/output/checkpoint.hpp"
#include "lpm/output/history.hpp"
#include "lpm/output/snapshot.hpp"

namespace fs = std::filesystem;

namespace {

using lpm::test::slurp;

// A notched [0/90] IM7 coupon (640 particles) pulled in 6 increments: bonds break from the
// fourth on, with cut-backs and re-equilibrations (failure rows).
std::string notched_coupon(int vtk_every, int checkpoint_every) {
  return lpm::test::notched_cross_ply("0.0144", 6,
                                      R"(  "failure": {"enabled": true},
  "output": {"vtk_every": )" + std::to_string(vtk_every) +
                                          R"(, "checkpoint_every": )" +
                                          std::to_string(checkpoint_every) +
                                          R"(, "fields": ["displacement", "damage"],
             "profiles": [{"name": "mid", "line": {"axis": "x", "at": [0.8, 0.4]}}]})");
}

// A 6-particle bar pushed onto a fixed 'stop' layer: at increment 2 of 4 bonds of zero length
// make the forces non-finite and the relaxation diverges (as hard 8 in tests/hard).
std::string crushed_bar(int checkpoint_every) {
  return R"({"title": "crush", "units": "mm-N-MPa", "lattice": {"radius": 0.5},
  "materials": {"m": {"E": 1000, "nu": 0.25}},
  "laminate": {"plies": [{"material": "m", "thickness": 2}]},
  "specimen": {"length": 6, "width": 2},
  "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
               {"name": "stop", "region": {"box": [[4.4, -1, -1], [4.6, 9, 9]]}, "fix": ["x", "y", "z"]},
               {"name": "right", "region": {"face": "x+"}, "displacement": {"x": -2}, "fix": ["y", "z"]}],
  "loading": {"increments": 4},
  "output": {"vtk_every": 0, "checkpoint_every": )" +
         std::to_string(checkpoint_every) + "}}";
}

/// A request for `scene_json`, written to <dir>/scene.json, output in <dir>/out.
lpm::app::RunRequest request_for(const fs::path& dir, const std::string& scene_json) {
  std::ofstream(dir / "scene.json") << scene_json;
  lpm::app::RunRequest request;
  request.config = dir / "scene.json";
  request.output = dir / "out";
  request.threads = 2;
  request.quiet = true;
  return request;
}

/// Every point as one letter: S started, r/f step/failure row, c cut back, a step accepted,
/// i/F increment accepted (F: final), x step failed, X run failed, I interrupted, E finished.
struct EventLog : lpm::app::RunObserver {
  std::string events;
  std::vector<int> increments_done;  // at each increment_accepted
  std::vector<double> displacement;  // at the last increment_accepted

  void started(const lpm::app::Simulation&) override { events += 'S'; }
  void row_recorded(const lpm::app::Simulation&, lpm::app::RowKind kind) override {
    events += kind == lpm::app::RowKind::step ? 'r' : 'f';
  }
  void cut_back(const lpm::app::Simulation&) override { events += 'c'; }
  void step_accepted(const lpm::app::Simulation&) override { events += 'a'; }
  void increment_accepted(const lpm::app::Simulation& sim, bool final) override {
    events += final ? 'F' : 'i';
    increments_done.push_back(sim.state().increment - 1);
    displacement = sim.displacement();
  }
  void step_failed(const lpm::app::Simulation&) override { events += 'x'; }
  std::string run_failed(const lpm::app::Simulation&) override {
    events += 'X';
    return {};
  }
  void interrupted(const lpm::app::Simulation&, const lpm::app::RunSummary&) override {
    events += 'I';
  }
  void finished(const lpm::app::Simulation&, const lpm::app::RunSummary&) override {
    events += 'E';
  }
};

/// Keeps a copy of every history row it is told about, and drops those a cut back undoes.
struct RowKeeper : lpm::app::RunObserver {
  std::vector<lpm::output::HistoryRow> rows;
  std::vector<std::string> group_names;

  void started(const lpm::app::Simulation& sim) override {
    for (const auto& g : sim.model().boundary.groups) group_names.push_back(g.name);
    rows = sim.history();
  }
  void row_recorded(const lpm::app::Simulation& sim, lpm::app::RowKind) override {
    rows.push_back(sim.history().back());
  }
  void row_replaced(const lpm::app::Simulation& sim) override {
    rows.back() = sim.history().back();
  }
  void cut_back(const lpm::app::Simulation& sim) override { rows.resize(sim.history().size()); }
  std::string csv() const {
    std::string text = lpm::output::history_header(group_names);
    for (const auto& row : rows) text += lpm::output::history_line(row);
    return text;
  }
};

std::size_t count(const std::string& s, char c) {
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), c));
}

}  // namespace

TEST_CASE("run driver: the observers are called at the named points, in order and count") {
  const auto dir = lpm::test::scratch_dir("run", "order");
  auto request = request_for(dir, notched_coupon(0, 0));
  EventLog log;
  RowKeeper keeper;
  request.observers = {&log, &keeper};
  std::ostringstream report;
  const auto summary = lpm::app::run_scene(request, report);
  const auto& e = log.events;
  INFO(e);
  CHECK(summary.stopped_by_signal == 0);
  CHECK(report.str().find("output: " + (dir / "out").string()) != std::string::npos);
  // Started once, then sub-steps (a row, its failure rows, cut back or accepted), each increment
  // closed by one increment_accepted, the last one final, then finished.
  CHECK(std::regex_match(e, std::regex("S(((rf*c)*rf*a)+i)*((rf*c)*rf*a)+FE")));
  CHECK(count(e, 'S') == 1);
  CHECK(count(e, 'E') == 1);
  CHECK(count(e, 'i') + count(e, 'F') == 6);
  CHECK(log.increments_done == std::vector<int>{1, 2, 3, 4, 5, 6});
  CHECK(count(e, 'r') == count(e, 'a') + count(e, 'c'));  // every sub-step ends one way
  // The scene exercises what the driver must handle: bonds break, steps are cut back.
  CHECK(count(e, 'f') > 0);
  CHECK(count(e, 'c') > 0);
  CHECK(count(e, 'x') + count(e, 'X') + count(e, 'I') == 0);
  // The rows that stay: those of accepted steps, as many as the summary and history.csv have.
  const std::string history = slurp(dir / "out" / "history.csv");
  CHECK(keeper.rows.size() == static_cast<std::size_t>(summary.rows));
  CHECK(static_cast<std::size_t>(std::count(history.begin(), history.end(), '\n')) ==
        keeper.rows.size() + 1);
  fs::remove_all(dir);
}

TEST_CASE("run driver: an observer that keeps the rows sees exactly the rows of history.csv") {
  const auto dir = lpm::test::scratch_dir("run", "rows");
  auto request = request_for(dir, notched_coupon(0, 0));
  RowKeeper keeper;
  request.observers = {&keeper};
  std::ostringstream report;
  lpm::app::run_scene(request, report);
  REQUIRE(keeper.rows.size() > 6);  // more rows than increments: failure rows
  CHECK(keeper.csv() == slurp(dir / "out" / "history.csv"));  // wall_seconds included
  // The profiles of a finished run are written.
  CHECK(fs::exists(dir / "out" / "profiles" / "mid.csv"));
  fs::remove_all(dir);
}

TEST_CASE("run driver: VTK every 4 and checkpoints every 4 increments, and after the last") {
  const auto dir = lpm::test::scratch_dir("run", "cadence");
  auto request = request_for(dir, notched_coupon(4, 4));
  request.keep_checkpoints = true;
  std::ostringstream report;
  lpm::app::run_scene(request, report);
  const auto out = dir / "out";
  // Kept checkpoints: after increments 4 and 6 (the last), nothing else.
  std::vector<std::string> kept;
  for (const auto& entry : fs::directory_iterator(out))
    if (entry.path().filename().string().rfind("checkpoint_", 0) == 0)
      kept.push_back(entry.path().filename().string());
  std::sort(kept.begin(), kept.end());
  CHECK(kept == std::vector<std::string>{"checkpoint_000004.h5", "checkpoint_000006.h5"});
  const auto c = lpm::output::read_checkpoint(out / "checkpoint_000004.h5");
  CHECK(c.state.increment == 5);
  CHECK(c.state.lambda == doctest::Approx(4 / 6.0).epsilon(1e-15));
  REQUIRE(c.vtk_entries.size() == 1);  // the snapshots written up to it
  CHECK(c.vtk_entries[0].first == 4);
  // checkpoint.h5 is the final state, the same file as the last kept one.
  const auto last = lpm::output::read_checkpoint(out / "checkpoint.h5");
  CHECK(last.state.increment == 7);
  CHECK(last.state.lambda == 1.0);
  CHECK(slurp(out / "checkpoint.h5") == slurp(out / "checkpoint_000006.h5"));
  CHECK(last.vtk_entries.size() == 2);
  // Snapshots after increments 4 and 6 (the last) only.
  std::vector<std::string> snapshots;
  for (const auto& entry : fs::directory_iterator(out / "vtk"))
    snapshots.push_back(entry.path().filename().string());
  std::sort(snapshots.begin(), snapshots.end());
  CHECK(snapshots == std::vector<std::string>{"series.pvd", lpm::output::snapshot_file_name(4),
                                              lpm::output::snapshot_file_name(6)});
  CHECK(report.str().find("checkpoints: 2 written") != std::string::npos);
  CHECK(report.str().find("vtk: 2 snapshot(s)") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE(
    "run driver: a stop signal in a cascade abandons the step; the last accepted state is "
    "checkpointed") {
  const auto dir = lpm::test::scratch_dir("run", "signal");
  auto request = request_for(dir, notched_coupon(0, 0));  // no periodic checkpoint
  std::atomic<int> stop{0};
  request.stop_signal = &stop;
  // As a SIGINT would: at the first failure row after a sub-step of the same increment was
  // accepted, so that the next re-equilibration is abandoned and the last accepted state lies
  // inside an increment.
  struct StopInCascade : EventLog {
    std::atomic<int>* stop = nullptr;
    bool accepted_in_increment = false;
    std::size_t rows_accepted = 0;
    double lambda_accepted = 0;
    void row_recorded(const lpm::app::Simulation& sim, lpm::app::RowKind kind) override {
      EventLog::row_recorded(sim, kind);
      if (kind == lpm::app::RowKind::failure && accepted_in_increment) stop->store(SIGINT);
    }
    void step_accepted(const lpm::app::Simulation& sim) override {
      EventLog::step_accepted(sim);
      accepted_in_increment = true;
      rows_accepted = sim.history().size();
      lambda_accepted = sim.state().lambda;
    }
    void increment_accepted(const lpm::app::Simulation& sim, bool final) override {
      EventLog::increment_accepted(sim, final);
      accepted_in_increment = false;
    }
  } observer;
  observer.stop = &stop;
  request.observers = {&observer};
  std::ostringstream report;
  const auto summary = lpm::app::run_scene(request, report);
  INFO(observer.events);
  CHECK(summary.stopped_by_signal == SIGINT);
  CHECK(std::regex_search(observer.events, std::regex("rfI$")));  // abandoned, then interrupted
  CHECK(count(observer.events, 'E') == 0);
  const auto out = dir / "out";
  REQUIRE(fs::exists(out / "checkpoint.h5"));
  const auto c = lpm::output::read_checkpoint(out / "checkpoint.h5");
  CHECK(c.state.history.size() == observer.rows_accepted);
  CHECK(c.state.lambda == observer.lambda_accepted);
  // A sub-step: between increments 3 and 4 (of 6), the fourth not done.
  CHECK(c.state.increment == 4);
  CHECK(c.state.lambda > 3 / 6.0);
  CHECK(c.state.lambda < 4 / 6.0);
  CHECK(c.state.cut_level > 0);
  CHECK(static_cast<std::size_t>(summary.rows) == observer.rows_accepted);
  const auto json = nlohmann::json::parse(slurp(out / "summary.json"));
  CHECK(json["completed"] == false);
  CHECK_FALSE(fs::exists(out / "profiles"));  // only a finished run writes its profiles
  fs::remove_all(dir);
}

TEST_CASE("run driver: a failed step checkpoints the last good state and says where") {
  for (const int every : {0, 1}) {
    CAPTURE(every);
    const auto dir = lpm::test::scratch_dir("run", "failed" + std::to_string(every));
    auto request = request_for(dir, crushed_bar(every));
    EventLog log;
    request.observers = {&log};
    std::ostringstream report;
    std::string message;
    try {
      lpm::app::run_scene(request, report);
    } catch (const lpm::RunError& e) {
      message = e.what();
    }
    INFO(message);
    INFO(log.events);
    CHECK(message.find("increment 2") != std::string::npos);
    CHECK(message.find("diverged") != std::string::npos);
    CHECK(std::regex_match(log.events, std::regex("SraixX")));
    if (every == 0)  // written now, from the copy kept after increment 1
      CHECK(message.find("the last good state (after increment 1, load factor 0.25") !=
            std::string::npos);
    else  // the periodic checkpoint after increment 1 is it
      CHECK(message.find("the last good state (after increment 1) is in") != std::string::npos);
    const auto out = dir / "out";
    const auto c = lpm::output::read_checkpoint(out / "checkpoint.h5");
    CHECK(c.state.increment == 2);
    CHECK(c.state.lambda == 0.25);
    CHECK(c.state.history.size() == 1);
    CHECK(c.state.displacement == log.displacement);
    // history.csv, written when the step failed: the good row and the failed step's none.
    const std::string history = slurp(out / "history.csv");
    CHECK(std::count(history.begin(), history.end(), '\n') == 2);
    CHECK_FALSE(fs::exists(out / "summary.json"));
    fs::remove_all(dir);
  }
}

TEST_CASE(
    "run driver: stopped by a signal after increment 4 and resumed with RunRequest::restart, the "
    "run ends as an uninterrupted one") {
  const auto dir = lpm::test::scratch_dir("run", "resume");
  const auto ref_dir = dir / "ref", cut_dir = dir / "cut";
  fs::create_directories(ref_dir);
  fs::create_directories(cut_dir);
  std::ostringstream report;
  auto ref = request_for(ref_dir, notched_coupon(0, 0));
  lpm::app::run_scene(ref, report);

  auto cut = request_for(cut_dir, notched_coupon(0, 0));
  std::atomic<int> stop{0};
  cut.stop_signal = &stop;
  lpm::app::RunCallbacks stop_after_4;
  stop_after_4.on_increment = [&stop](const lpm::app::Simulation& sim, bool) {
    if (sim.state().increment - 1 == 4) stop = SIGTERM;
  };
  cut.observers = {&stop_after_4};
  REQUIRE(lpm::app::run_scene(cut, report).stopped_by_signal == SIGTERM);
  // Resumed into the same directory, as `lpm-dr --restart out/checkpoint.h5` would.
  cut.stop_signal = nullptr;
  cut.restart = cut_dir / "out" / "checkpoint.h5";
  EventLog log;
  cut.observers = {&log};
  CHECK(lpm::app::run_scene(cut, report).stopped_by_signal == 0);
  CHECK(log.increments_done == std::vector<int>{5, 6});  // only the increments left
  // history.csv but its wall_seconds column, and the final state.
  auto strip_wall = [](const std::string& csv) {
    std::istringstream in(csv);
    std::string line, out;
    while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
    return out;
  };
  CHECK(strip_wall(slurp(ref_dir / "out" / "history.csv")) ==
        strip_wall(slurp(cut_dir / "out" / "history.csv")));
  CHECK(slurp(ref_dir / "out" / "profiles" / "mid.csv") ==
        slurp(cut_dir / "out" / "profiles" / "mid.csv"));
  fs::remove_all(dir);
}
