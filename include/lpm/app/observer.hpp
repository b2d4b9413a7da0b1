#pragma once
// The named points of a run at which its outputs hook in (docs/architecture.md "The data flow of
// a run"). Simulation::run calls every registered observer, in the order they were added, at
// each point; the outputs of the executable (history, summary, VTK and checkpoint cadence, the
// last good state, profiles: app/outputs.hpp) are observers, and so is anything a test wants to
// watch. An observer only reads the simulation; a stop is asked for through
// RunOptions::stop_signal.
#include <functional>
#include <string>

namespace lpm::app {

class Simulation;
struct RunSummary;

/// Which relaxation a history row is the converged state of.
enum class RowKind {
  step,     // the first relaxation of a (sub-)step at its new load factor
  failure,  // a re-equilibration at the same load factor after a batch of bonds broke
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  /// Before the first step, the state being the fresh or the restored one.
  virtual void started(const Simulation&) {}
  /// A history row was appended (rows of a step that is later cut back are reported too; the
  /// cut back removes them from the history again).
  virtual void row_recorded(const Simulation&, RowKind) {}
  /// The last history row was replaced: a cascade's last row, relaxed to the cascade tolerance, was
  /// relaxed again to the full tolerance (the same bonds broken; docs/solvers.md, "Cascade
  /// tolerance"). An observer that keeps rows replaces its copy of the last one.
  virtual void row_replaced(const Simulation&) {}
  /// A step was undone (a cascade ran away, or it overshot the onset of breaking) and is retried
  /// with half the step: the state and history are those before it again.
  virtual void cut_back(const Simulation&) {}
  /// A (sub-)step was accepted: its rows stay.
  virtual void step_accepted(const Simulation&) {}
  /// A whole increment was accepted; `final`: it is the last one the run will do.
  virtual void increment_accepted(const Simulation&, bool /*final*/) {}
  /// A relaxation did not converge or diverged; the state is that of the failed step, and a
  /// RunError follows.
  virtual void step_failed(const Simulation&) {}
  /// The run stops with a RunError (a failed step, or an output that could not be written).
  /// Returns a note for the error message (one line; empty for none).
  virtual std::string run_failed(const Simulation&) { return {}; }
  /// A stop signal abandoned the current step; the state is the last accepted one.
  virtual void interrupted(const Simulation&, const RunSummary&) {}
  /// The run ended without a signal: every increment done, or the load-drop stop.
  virtual void finished(const Simulation&, const RunSummary&) {}
};

/// An observer made of optional callbacks, one per point (for tests and small tools).
struct RunCallbacks : RunObserver {
  std::function<void(const Simulation&, RowKind)> on_row;
  std::function<void(const Simulation&, bool)> on_increment;

  void row_recorded(const Simulation& sim, RowKind kind) override {
    if (on_row) on_row(sim, kind);
  }
  void increment_accepted(const Simulation& sim, bool final) override {
    if (on_increment) on_increment(sim, final);
  }
};

}  // namespace lpm::app
