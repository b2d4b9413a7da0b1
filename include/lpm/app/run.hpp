#pragma once
// The run driver behind the executable (docs/cli.md): a scene file in, a finished (or stopped)
// run out. Reads the config, builds the model, resumes from a checkpoint if asked, and runs the
// Simulation with the outputs of docs/cli.md "Output directory" as its observers
// (app/outputs.hpp). The command line (src/app/main.cpp) only parses its flags into a
// RunRequest, calls validate_scene or run_scene, and maps errors to exit codes.
#include <atomic>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <vector>

#include "lpm/app/observer.hpp"
#include "lpm/app/simulation.hpp"

namespace lpm::app {

/// What the command line asks for (docs/cli.md "Command line").
struct RunRequest {
  std::filesystem::path config;                   // --config
  int threads = 1;                                // --threads: OpenMP threads
  std::optional<std::filesystem::path> output;    // --output: overrides output.directory
  std::optional<std::filesystem::path> restart;   // --restart CHECKPOINT.h5
  bool keep_checkpoints = false;                  // --keep-checkpoints
  bool quiet = false;                             // --quiet
  const std::atomic<int>* stop_signal = nullptr;  // set asynchronously by SIGINT/SIGTERM
  /// Called once the model is built and the output directory is usable, before anything is
  /// written: the executable installs its signal handlers here.
  std::function<void()> on_ready;
  /// Further observers, called after the outputs at every point (tests).
  std::vector<RunObserver*> observers;
};

/// --validate: check the scene (and the --restart checkpoint against it), print the model's and
/// the solver's summary on `out`; runs nothing and creates nothing. InputError if it would not
/// run.
void validate_scene(const RunRequest& request, std::ostream& out);

/// Run the scene to the end, writing the output directory's files (docs/cli.md); progress and
/// notes on stderr, the closing report on `out`. InputError for bad input (config, flags,
/// checkpoint); RunError when the run fails, noting where the last good state is checkpointed.
/// After a stop signal the summary's stopped_by_signal says which.
RunSummary run_scene(const RunRequest& request, std::ostream& out);

}  // namespace lpm::app
