#pragma once
// The outputs of a run as observers (app/observer.hpp) of the files docs/cli.md "Output
// directory" lists: history.csv, summary.json, the VTK snapshot cadence, the checkpoint cadence
// with the last good state, and the profiles. app::run_scene (app/run.hpp) adds them to a
// Simulation in this order: history, summary, VTK, checkpoint, profiles (a checkpoint lists the
// snapshots written before it). The files go to RunOptions::output_directory; VtkOutput and
// CheckpointOutput are given it when they are made, as they prepare it then.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "lpm/app/model.hpp"
#include "lpm/app/observer.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/core/collective.hpp"
#include "lpm/output/checkpoint.hpp"
#include "lpm/output/snapshot.hpp"
#include "lpm/output/vtk.hpp"

namespace lpm::app {

/// Temporaries of lpm-dr's atomic writes (NAME.tmp.PID) in `directory` that a killed process
/// (SIGKILL, power loss) left behind, removed once that process no longer exists.
void remove_stale_temporaries(const std::filesystem::path& directory);

/// history.csv in RunOptions::output_directory (created at the start): after every accepted step,
/// when a step failed, at the end, and during a long cascade at one load at most every 2 s.
class HistoryFile : public RunObserver {
 public:
  void started(const Simulation& sim) override;
  void row_recorded(const Simulation& sim, RowKind kind) override;
  void step_accepted(const Simulation& sim) override { write(sim); }
  void step_failed(const Simulation& sim) override { write(sim); }
  void interrupted(const Simulation& sim, const RunSummary&) override { write(sim); }
  void finished(const Simulation& sim, const RunSummary&) override { write(sim); }

 private:
  void write(const Simulation& sim);
  double last_write_ = 0;  // Simulation::elapsed() at the last write
};

/// summary.json in RunOptions::output_directory at the end of the run ("completed": false after
/// a signal).
class SummaryFile : public RunObserver {
 public:
  void interrupted(const Simulation& sim, const RunSummary& summary) override {
    write(sim, summary);
  }
  void finished(const Simulation& sim, const RunSummary& summary) override { write(sim, summary); }

 private:
  static void write(const Simulation& sim, const RunSummary& summary);
};

/// vtk/snapshot_NNNNNN.vtu (NNNNNN = increments done) every output.vtk_every increments and
/// after the last one, listed in vtk/series.pvd. In a distributed run (`collective` not null)
/// every process writes its owned particles as the piece vtk/snapshot_NNNNNN_pRRRR.vtu and
/// process 0, once every piece is on disk, the vtk/snapshot_NNNNNN.pvtu that lists them and the
/// .pvd (docs/distributed.md, "VTK snapshots"); a piece one process cannot write stops every
/// process with a RunError.
class VtkOutput : public RunObserver {
 public:
  /// Creates `directory`/vtk (and clears its stale temporaries) when the scene asks for VTK.
  VtkOutput(const Model& model, const std::filesystem::path& directory, bool quiet,
            const core::Collective* collective = nullptr);
  /// After a restart: the .pvd lists the snapshots written up to the checkpoint (those present).
  void restore_series(const std::vector<output::VtkSeries::Entry>& entries);
  const std::vector<output::VtkSeries::Entry>& entries() const { return series_.entries(); }

  void increment_accepted(const Simulation& sim, bool final) override;
  /// The last state has its snapshot (a restart from a finished run's checkpoint runs no
  /// increment).
  void finished(const Simulation& sim, const RunSummary&) override;
  /// "vtk: N snapshot(s), ..." or "" when none was written.
  std::string statistics(double run_seconds) const;

 private:
  void snapshot(const Simulation& sim, int done, const double* shell_sums);

  // A distributed run's snapshot: this process's piece, then process 0's .pvtu and .pvd.
  output::SnapshotStats partitioned_snapshot(const Simulation& sim, int done,
                                             const double* shell_sums);

  const Model& model_;
  const core::Collective* collective_;
  output::VtkSeries series_;
  bool quiet_;
  int snapshots_ = 0;
  std::uintmax_t bytes_ = 0;
  double seconds_ = 0;
};

/// The checkpoint identity of `model` built from the config file `config` (read again here):
/// the single-process one, or with `part` a distributed run's (collective, docs/distributed.md
/// "Checkpoints"). InputError for inconsistent failure data.
output::ModelIdentity checkpoint_identity(const Model& model, const std::filesystem::path& config,
                                          const output::LatticePart* part = nullptr);

/// checkpoint.h5 every output.checkpoint_every increments and after the last one (with
/// `keep_checkpoints` also kept as checkpoint_NNNNNN.h5), after a stop signal, and the last good
/// state (the start, or the last accepted increment) after a RunError.
class CheckpointOutput : public RunObserver {
 public:
  /// `part`: a distributed run's, whose processes write every checkpoint together into one file
  /// (the kept copies are made by process 0).
  CheckpointOutput(const Model& model, output::ModelIdentity identity,
                   const std::filesystem::path& directory, bool keep_checkpoints, bool quiet,
                   const VtkOutput& vtk, output::LatticePart part = {});

  /// The state a run starts from is good, too.
  void started(const Simulation& sim) override { remember_good_state(sim, false); }
  void increment_accepted(const Simulation& sim, bool final) override;
  /// Make sure the last state is checkpointed.
  void finished(const Simulation& sim, const RunSummary&) override;
  /// The simulation rolled back to its last accepted (sub-)step: checkpoint it.
  void interrupted(const Simulation& sim, const RunSummary&) override;
  /// Checkpoint the last accepted increment (the simulation's own state is that of the failed
  /// step) and say where it is.
  std::string run_failed(const Simulation& sim) override;
  /// "checkpoints: N written, ..." or "" when none was written.
  std::string statistics(double run_seconds) const;

 private:
  // `keep`: also keep it as checkpoint_NNNNNN.h5 (periodic checkpoints only, so a kept file is
  // always the state after whole increments).
  void checkpoint(const RunState& state, double wall, const std::vector<std::uint8_t>& bonds,
                  bool keep = false);
  // What a checkpoint after a RunError needs: the state after the last accepted increment. Not
  // copied while the checkpoint on disk already is that state.
  void remember_good_state(const Simulation& sim, bool on_disk);

  const Model& model_;
  output::ModelIdentity identity_;
  std::filesystem::path directory_, path_;
  bool keep_, quiet_;
  const VtkOutput& vtk_;
  output::LatticePart part_;
  RunState good_;
  std::vector<std::uint8_t> good_bonds_;
  double good_wall_ = 0;
  bool good_on_disk_ = false;
  int checkpoints_ = 0;
  std::uintmax_t bytes_ = 0;
  double seconds_ = 0;
};

/// profiles/<name>.csv (output.profiles) in RunOptions::output_directory when the run finished
/// (not after a signal or a failure).
class ProfilesOutput : public RunObserver {
 public:
  void finished(const Simulation& sim, const RunSummary&) override;
};

}  // namespace lpm::app
