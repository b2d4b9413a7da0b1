#pragma once
// The run driver: load increments, warm start, relaxation, progressive bond breaking with
// cut-back, measurements, output files.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "lpm/app/model.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/output/history.hpp"
#include "lpm/output/run_state.hpp"
#include "lpm/solver/relaxation.hpp"

namespace lpm::app {

struct RunOptions {
  std::filesystem::path output_directory;
  int threads = 1;
  bool quiet = false;
  const std::atomic<int>* stop_signal = nullptr;  // set asynchronously by SIGINT/SIGTERM
};

/// The run state is the record a checkpoint stores (output/run_state.hpp); the driver owns one.
using io::RunState;

/// Copy every field of `from` into `to` but the history rows (the callers keep those
/// incrementally); the per-DOF arrays only with `arrays` (otherwise `to`'s are released).
void copy_run_state(const RunState& from, RunState& to, bool arrays);

struct RunSummary {
  std::int64_t total_iterations = 0;
  std::int64_t broken_bonds = 0;
  double peak_load = 0, peak_displacement = 0, initial_stiffness = 0;
  double wall_seconds = 0;
  int rows = 0;
  int stopped_by_signal = 0;
};

/// The solver method a config value stands for (`auto`: docs/solvers.md).
solver::Method solver_method(io::SolverMethod method);

/// For --validate: which method the run will use and, for the factor methods, the factor's exact
/// size and cost from its symbolic analysis (the ordering runs; no numeric work), and whether it
/// fits the memory limit (half the available memory) or the run will use ADR instead.
std::string describe_solver(const Model& model);

class Simulation {
 public:
  Simulation(Model& model, RunOptions options);

  /// Replace the fresh state by a restored one (checkpoint restart).
  void restore(RunState state);
  RunSummary run();

  const RunState& state() const { return state_; }
  const std::vector<io::HistoryRow>& history() const { return state_.history; }
  const std::vector<double>& displacement() const { return state_.displacement; }
  /// Called after every accepted increment (checkpoint and VTK writers hook in here).
  std::function<void(const Simulation&, bool final)> on_increment;
  /// Called after every history row (each converged relaxation, including every re-equilibration
  /// after bonds broke; rows of a step that is later cut back are reported too).
  std::function<void(const Simulation&)> on_row;

  const solver::DynamicRelaxation& relaxation() const { return relaxation_; }
  const Model& model() const { return model_; }
  int loaded_group() const { return loaded_group_; }
  int loaded_axis() const { return loaded_axis_; }
  double elapsed() const;

 private:
  enum class Outcome { accepted, cut_back, interrupted };
  /// After a break: stop relaxing once the load has clearly fallen below the stop fraction of the
  /// peak (solver::RelaxationSettings::early_exit), or nothing when the scene has no such stop.
  std::function<bool(const std::vector<double>&)> post_peak_exit(std::size_t history_mark) const;
  /// Largest |load| of the loaded group: before this step, or in its rows from `history_mark` on.
  double peak_since(std::size_t history_mark) const;
  Outcome advance(double lambda_target, const solver::RelaxationSettings& settings, bool allow_cut);
  io::HistoryRow measure(int increment, double load_factor, std::int64_t iterations,
                         double residual, std::int64_t broken_now);
  double loaded_force(const io::HistoryRow& row) const;
  void write_history() const;
  void write_summary(const RunSummary& summary) const;
  void progress_line(double load_factor, std::int64_t iterations, double residual, bool final);
  [[noreturn]] void fail_unconverged(double lambda, const solver::RelaxationStats& stats,
                                     const solver::RelaxationSettings& settings);

  Model& model_;
  RunOptions options_;
  solver::DynamicRelaxation relaxation_;
  RunState state_;
  std::vector<double> critical_;
  failure::BondBreaker breaker_;
  std::vector<std::uint8_t> saved_bond_state_;
  RunState saved_state_;  // the state at the start of a step, without history rows (undo)
  std::vector<double> shell_scratch_;
  std::vector<std::string> group_names_;
  std::chrono::steady_clock::time_point start_;
  int loaded_group_ = -1, loaded_axis_ = 0;
  double peak_abs_load_ = 0;
  double last_history_write_ = 0;
  bool tty_ = false;
};

}  // namespace lpm::app
