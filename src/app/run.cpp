#include "lpm/app/run.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "lpm/app/model.hpp"
#include "lpm/app/outputs.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/output/atomic_file.hpp"
#include "lpm/output/checkpoint.hpp"

namespace lpm::app {

namespace {

// --validate creates nothing: check that the output directory exists and is writable, or that
// its nearest existing ancestor is a writable directory (a run would create the rest).
void check_output_directory(const std::filesystem::path& directory, const std::string& what) {
  std::error_code ec;
  std::filesystem::path p = directory;
  while (!p.empty() && !std::filesystem::exists(p, ec)) p = p.parent_path();
  if (p.empty()) p = ".";
  if (!std::filesystem::is_directory(p, ec))
    throw InputError(what + ": cannot create directory '" + directory.string() + "': '" +
                     p.string() + "' is not a directory");
  if (::access(p.c_str(), W_OK | X_OK) != 0)
    throw InputError(what + ": cannot create directory '" + directory.string() + "': '" +
                     p.string() + "' is not writable");
}

// Read a checkpoint for --restart and check it against the model; InputError (exit 2) otherwise.
output::Checkpoint load_restart(const std::filesystem::path& path, const Model& model,
                                const output::ModelIdentity& identity) {
  try {
    auto c = output::read_checkpoint(path);  // missing, truncated, corrupted, not a checkpoint
    if (c.identity.fingerprint_kind == output::kRowsFingerprint) {
      // A distributed run's checkpoint (docs/distributed.md, "Checkpoints"): its fingerprint is
      // of the rows, which one process forms as well.
      auto rows = identity;
      rows.model_fingerprint = output::partitioned_model_fingerprint(model_parts(model), {});
      rows.fingerprint_kind = output::kRowsFingerprint;
      output::check_compatible(c, rows, path);
    } else {
      output::check_compatible(c, identity, path);  // foreign scene, edited model, other version
    }
    output::check_bond_states(model_parts(model), c.bond_state, path);
    return c;
  } catch (const InputError& e) {
    throw InputError(std::string("--restart: ") + e.what());
  }
}

// The scene and its model, built from the config file; errors name the file.
Model load_model(const RunRequest& request) {
  omp_set_num_threads(request.threads);
  const std::string config = request.config.string();
  const auto scene = config::load_scene(config);
  try {
    return build_model(scene);
  } catch (const InputError& e) {  // name the file, as the parser's messages do
    throw InputError(config + ": " + e.what());
  }
}

std::filesystem::path output_directory(const RunRequest& request, const Model& model) {
  return request.output ? *request.output : model.scene.output.directory;
}

std::string output_what(const RunRequest& request) {
  return request.output ? "--output" : request.config.string() + ": output.directory";
}

output::ModelIdentity identity_of(const Model& model, const RunRequest& request) {
  return checkpoint_identity(model, request.config);
}

}  // namespace

void validate_scene(const RunRequest& request, std::ostream& out) {
  const auto model = load_model(request);
  check_output_directory(output_directory(request, model), output_what(request));
  out << describe_model(model);
  out << describe_solver(model);
  if (request.restart) {  // check the checkpoint against the scene, too
    const auto& path = *request.restart;
    const auto checkpoint = load_restart(path, model, identity_of(model, request));
    out << "ok: checkpoint " << path.string() << " belongs to this scene ("
        << checkpoint.state.increment - 1 << " of " << model.scene.increments
        << " increments done, load factor " << checkpoint.state.lambda << ", "
        << checkpoint.state.history.size() << " history rows)\n";
  }
  out << "ok: the scene is valid\n";
}

RunSummary run_scene(const RunRequest& request, std::ostream& out) {
  auto model = load_model(request);
  const auto& scene = model.scene;
  const auto directory = output_directory(request, model);
  output::ensure_writable_directory(directory, output_what(request));  // before any work
  if (!request.quiet)
    for (const auto& w : model.warnings) std::cerr << "warning: " << w << "\n";

  RunOptions options;
  options.output_directory = directory;
  options.threads = request.threads;
  options.quiet = request.quiet;
  options.stop_signal = request.stop_signal;
  if (request.on_ready) request.on_ready();

  Simulation simulation(model, options);
  const auto identity = identity_of(model, request);
  HistoryFile history;
  SummaryFile summary_file;
  VtkOutput vtk(model, directory, request.quiet);
  remove_stale_temporaries(directory);
  CheckpointOutput checkpoints(model, identity, directory, request.keep_checkpoints, request.quiet,
                               vtk);
  ProfilesOutput profiles;
  if (request.restart) {
    const auto& path = *request.restart;
    auto checkpoint = load_restart(path, model, identity);
    if (!request.quiet)
      std::cerr << "resuming from " << path.string() << ": " << checkpoint.state.increment - 1
                << " of " << scene.increments << " increments done, load factor "
                << checkpoint.state.lambda << ", " << checkpoint.state.history.size()
                << " history rows\n";
    // Into the existing buffer: the simulation's lattice view points at it.
    std::copy(checkpoint.bond_state.begin(), checkpoint.bond_state.end(),
              model.bonds.state.begin());
    simulation.restore(std::move(checkpoint.state));
    vtk.restore_series(checkpoint.vtk_entries);
  }
  for (RunObserver* observer :
       std::initializer_list<RunObserver*>{&history, &summary_file, &vtk, &checkpoints, &profiles})
    simulation.add_observer(*observer);
  for (RunObserver* observer : request.observers) simulation.add_observer(*observer);

  const RunSummary summary = simulation.run();

  char line[256];
  std::snprintf(line, sizeof line, ": %zu particles, %d rows, %lld iterations, %.2f s\n",
                model.particles.size(), summary.rows,
                static_cast<long long>(summary.total_iterations), summary.wall_seconds);
  out << scene.title << line;
  std::snprintf(line, sizeof line,
                "peak load %.6g at displacement %.6g; initial stiffness %.6g; broken bonds %lld\n",
                summary.peak_load, summary.peak_displacement, summary.initial_stiffness,
                static_cast<long long>(summary.broken_bonds));
  out << line;
  const double run_seconds = simulation.elapsed() - simulation.state().wall_offset;
  out << vtk.statistics(run_seconds) << checkpoints.statistics(run_seconds);
  out << "output: " << directory.string() << "\n";
  return summary;
}

}  // namespace lpm::app
