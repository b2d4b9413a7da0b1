#pragma once
// The stepping of a run: load increments, warm start, relaxation, progressive bond breaking with
// cut-back, measurements. What is written, and when, is up to the observers (app/observer.hpp;
// the executable's outputs are app/outputs.hpp, put together by app/run.hpp).
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lpm/app/model.hpp"
#include "lpm/app/observer.hpp"
#include "lpm/core/collective.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/failure/shared_lattice.hpp"
#include "lpm/output/history.hpp"
#include "lpm/output/run_state.hpp"
#include "lpm/solver/local.hpp"
#include "lpm/solver/solver.hpp"
#include "lpm/solver/sparse_factor.hpp"

namespace lpm::app {

struct RunOptions {
  std::filesystem::path output_directory;  // where the output observers write (app/outputs.hpp)
  int threads = 1;                         // reported in summary.json
  bool quiet = false;                      // no progress line, no solver notes
  const std::atomic<int>* stop_signal = nullptr;  // set asynchronously by SIGINT/SIGTERM
  // A distributed run (app/distributed_run.hpp, docs/distributed.md): the model is this process's
  // part; the solver's ghost exchange and every global sum go through `collective`. Null: one
  // process, the whole lattice.
  const core::Collective* collective = nullptr;
  std::int64_t total_particles = 0, total_bonds = 0;  // of the whole lattice, for summary.json
};

/// The run state is the record a checkpoint stores (output/run_state.hpp); the driver owns one.
using output::RunState;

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
  // Factorisations (newton-factor) or AMG set-ups (newton-amg) of this process's run: a resumed
  // run counts its own (not part of the run state, so not bitwise a restart's).
  std::int64_t preconditioner_builds = 0;
};

/// The solver method a config value stands for: itself, or for `auto` the choice of
/// choose_automatic for `model`'s factor (docs/solvers.md, "Choosing a method"); in a distributed
/// run's part (the factor is not distributed) newton_amg when the build has hypre, else adr.
/// Never SolverMethod::automatic.
config::SolverMethod resolve_solver_method(config::SolverMethod method, const Model& model);

/// Factor bytes per DOF above which, when the build has hypre, BoomerAMG is chosen over a factor
/// that fits: the factor's solves grow faster than the lattice (measured on the open-hole
/// family, docs/solvers.md "Choosing a method").
inline constexpr double kAmgBeyondFactorBytesPerDof = 5.0e3;

/// `auto`'s rule, given what the build has and the factor's size (`factor` is read only when the
/// build has a sparse factor): newton_factor when it fits in `memory_limit` bytes and, if hypre is
/// built too, holds at most kAmgBeyondFactorBytesPerDof bytes per DOF; else newton_amg when hypre
/// is built; else newton_factor if the build has a factor (it then refuses itself and ADR runs,
/// the rule's last resort, without a second analysis); else adr.
config::SolverMethod choose_automatic(bool factor_built, bool amg_built,
                                      const solver::FactorEstimate& factor, double memory_limit);

/// For --validate: which method the run will use and, for the factor methods, the factor's exact
/// size and cost from its symbolic analysis (the ordering runs; no numeric work), and whether it
/// fits the memory limit (half the available memory) or the run will use ADR instead.
std::string describe_solver(const Model& model);

class Simulation {
 public:
  Simulation(Model& model, RunOptions options);

  /// Replace the fresh state by a restored one (checkpoint restart).
  void restore(RunState state);
  /// `observer` is called at the named points of every later run() (app/observer.hpp), after the
  /// ones added before it. It must outlive the run.
  void add_observer(RunObserver& observer) { observers_.push_back(&observer); }
  /// Run to the end: every increment, the load-drop stop or a stop signal. A RunError (a step
  /// that failed, an output that could not be written) carries the observers' notes.
  RunSummary run();

  const RunState& state() const { return state_; }
  const std::vector<output::HistoryRow>& history() const { return state_.history; }
  const std::vector<double>& displacement() const { return state_.displacement; }

  const solver::Solver& solver() const { return *solver_; }
  const Model& model() const { return model_; }
  const RunOptions& options() const { return options_; }
  int loaded_group() const { return loaded_group_; }
  int loaded_axis() const { return loaded_axis_; }
  double elapsed() const;

 private:
  enum class Outcome { accepted, cut_back, interrupted };
  /// One (sub-)step to `lambda_target`: begin_step, warm_start, relax_and_record, break_cascade,
  /// then accept_step, or undo_step on a cut back or a signal.
  Outcome advance(double lambda_target, const solver::RelaxationSettings& settings, bool allow_cut);
  /// Remember everything a step changes, so that undo_step can restore it.
  void begin_step();
  /// Back to the state at begin_step (bond states, run state, history rows, frozen fragments).
  void undo_step();
  /// Extrapolate the last two converged states linearly in the load factor (frozen particles
  /// keep their displacement); the Newton methods start from the last equilibrium instead after
  /// a step in which bonds broke (solver::Solver::extrapolates_after_breaks).
  void warm_start(double lambda_target);
  /// Relax at `lambda_target` and append the converged state's history row (`broken_now`: bonds
  /// broken just before). False if a stop signal abandoned the relaxation; RunError if it failed.
  bool relax_and_record(double lambda_target, const solver::RelaxationSettings& settings,
                        std::int64_t broken_now, RowKind kind, bool replace_last = false);
  /// Break the most critical bond(s) and re-relax at the same load until nothing breaks. Returns
  /// cut_back when the step overshot the onset of breaking or the cascade runs away (and
  /// `allow_cut`).
  Outcome break_cascade(double lambda_target, solver::RelaxationSettings& settings, bool allow_cut);
  /// Before a failure row's relaxation: local re-equilibration around the particles whose bonds
  /// changed (solver/local.hpp).
  void relax_locally(double lambda_target, const solver::RelaxationSettings& settings);
  /// The step's load factor becomes the converged one; the peak and the load-drop stop follow.
  void accept_step(double lambda_target);
  /// The loaded group's load has fallen below failure.stop_at_load_fraction of `peak` after bonds
  /// broke (the post-peak stop).
  bool below_stop_fraction(double peak) const;
  /// Detached fragments: frozen_, and the critical stretches with their bonds masked.
  void find_frozen();
  const std::vector<double>& critical_in_use() const {
    return critical_masked_ ? masked_critical_ : critical_;
  }
  /// After a break: stop relaxing once the load has clearly fallen below the stop fraction of the
  /// peak (solver::RelaxationSettings::early_exit), or nothing when the scene has no such stop.
  std::function<bool(const std::vector<double>&)> post_peak_exit(std::size_t history_mark) const;
  /// Largest |load| of the loaded group: before this step, or in its rows from `history_mark` on.
  double peak_since(std::size_t history_mark) const;
  /// Bonds broke in the load step that ended at state_.lambda (its rows follow the previous
  /// step's).
  bool broke_in_last_step() const;
  /// The history row of the current state (no running totals: record_row adds those).
  output::HistoryRow measure(int increment, double load_factor, std::int64_t iterations,
                             double residual, std::int64_t broken_now) const;
  /// Append `row` with the running totals (external work, released energy) and its wall time.
  void record_row(output::HistoryRow row);
  double loaded_force(const output::HistoryRow& row) const;
  /// Members of boundary group `g` over every process (this model's owned ones on one process).
  double group_size(std::size_t g) const;
  RunSummary summarize() const;
  void progress_line(double load_factor, std::int64_t iterations, double residual, bool final);
  [[noreturn]] void fail_step(const std::string& message);

  Model& model_;
  RunOptions options_;
  std::unique_ptr<solver::Solver> solver_;
  RunState state_;
  std::vector<double> critical_;
  failure::BondBreaker breaker_;
  // The failure steps' view of the lattice: this process's part in a distributed run
  // (failure/shared_lattice.hpp), else the whole lattice.
  failure::SharedLattice shared_;
  std::vector<std::uint8_t> saved_bond_state_;
  std::vector<std::uint8_t> row_bond_state_;  // bond states before a row's breaks (mechanism seeds)
  // Local re-equilibration of failure rows (solver.local; null when off), what it did this run
  // (reported at the end), and its iterations, which the next recorded row adds to its own.
  std::unique_ptr<solver::LocalRelaxation> local_;
  solver::LocalSettings local_settings_;
  struct LocalTotals {
    std::int64_t rows = 0, settled = 0, cg_iterations = 0;
    double work = 0, region_particles = 0;
    std::size_t largest_region = 0;
  } local_totals_;
  std::int64_t pending_local_iterations_ = 0;
  std::int64_t tightened_rows_ = 0;         // cascade rows relaxed again to the full tolerance
  std::int64_t preconditioner_builds_ = 0;  // RunSummary::preconditioner_builds
  RunState saved_state_;          // the state at the start of a step, without history rows (undo)
  std::size_t history_mark_ = 0;  // history rows at the start of the step
  // Detached fragments of the current step: frozen particles (empty without failure) and the
  // critical stretches in use (critical_, or masked_critical_ with the fragments' bonds at 0).
  std::vector<std::uint8_t> frozen_;
  std::vector<double> masked_critical_;
  bool critical_masked_ = false;
  std::vector<RunObserver*> observers_;
  std::vector<double> shell_scratch_;
  std::chrono::steady_clock::time_point start_;
  int loaded_group_ = -1, loaded_axis_ = 0;
  double peak_abs_load_ = 0;
  bool tty_ = false;
};

}  // namespace lpm::app
