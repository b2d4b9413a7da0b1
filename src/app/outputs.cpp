#include "lpm/app/outputs.hpp"

#include <signal.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "lpm/core/error.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/output/atomic_file.hpp"
#include "lpm/output/history.hpp"
#include "lpm/output/profiles.hpp"
#include "lpm/output/snapshot.hpp"

namespace lpm::app {

namespace {

std::string megabytes(std::uintmax_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

std::string share(double seconds, double run_seconds) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f%%", run_seconds > 0 ? 100.0 * seconds / run_seconds : 0.0);
  return buf;
}

}  // namespace

void remove_stale_temporaries(const std::filesystem::path& directory) {
  std::error_code ec;
  if (!std::filesystem::is_directory(directory, ec)) return;
  for (const auto& entry : std::filesystem::directory_iterator(directory, ec)) {
    const std::string name = entry.path().filename().string();
    const auto tmp = name.rfind(".tmp.");
    if (tmp == std::string::npos || tmp + 5 >= name.size()) continue;
    bool ours = false;  // only the temporaries of the files lpm-dr writes
    for (const char* prefix :
         {"checkpoint", "history.csv", "summary.json", "series.pvd", "snapshot_"})
      ours = ours || name.rfind(prefix, 0) == 0;
    if (!ours) continue;
    const std::string digits = name.substr(tmp + 5);
    long pid = 0;
    const auto [end, err] = std::from_chars(digits.data(), digits.data() + digits.size(), pid);
    if (err != std::errc() || end != digits.data() + digits.size() || pid <= 0) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH)
      continue;  // still running (or not ours)
    std::filesystem::remove(entry.path(), ec);
  }
}

// ---- history.csv ---------------------------------------------------------------------------

void HistoryFile::started(const Simulation& sim) {
  output::ensure_writable_directory(sim.options().output_directory, "output.directory");
}

void HistoryFile::row_recorded(const Simulation& sim, RowKind kind) {
  // Long cascades at one load: keep history.csv current for whoever watches the run.
  if (kind == RowKind::failure && sim.elapsed() - last_write_ > 2.0) {
    write(sim);
    last_write_ = sim.elapsed();
  }
}

void HistoryFile::write(const Simulation& sim) {
  std::vector<std::string> names;
  for (const auto& g : sim.model().boundary.groups) names.push_back(g.name);
  std::string text = output::history_header(names);
  for (const auto& row : sim.history()) text += output::history_line(row);
  output::write_file_atomically(sim.options().output_directory / "history.csv", text);
}

// ---- summary.json --------------------------------------------------------------------------

void SummaryFile::write(const Simulation& sim, const RunSummary& s) {
  const auto& model = sim.model();
  nlohmann::ordered_json j;
  j["title"] = model.scene.title;
  j["config"] = model.scene.source.string();
  j["version"] = LPM_VERSION;
  j["units"] = config::units_name(model.scene.units);
  const auto& options = sim.options();
  if (options.collective) {  // a distributed run: this process's model is a part of the lattice
    j["particles"] = options.total_particles;
    j["bonds"] = options.total_bonds;
    j["ranks"] = options.collective->size();
  } else {
    j["particles"] = model.particles.size();
    j["bonds"] = model.bonds.num_bond_ends() / 2;
  }
  j["threads"] = options.threads;
  j["increments"] = model.scene.increments;
  j["rows"] = s.rows;
  j["wall_seconds"] = s.wall_seconds;
  j["total_iterations"] = s.total_iterations;
  j["preconditioner_builds"] = s.preconditioner_builds;
  j["broken_bonds"] = s.broken_bonds;
  if (sim.loaded_group() >= 0) {
    static constexpr const char* axis[] = {"x", "y", "z"};
    j["loaded_group"] = model.boundary.groups[static_cast<std::size_t>(sim.loaded_group())].name;
    j["loaded_component"] = axis[sim.loaded_axis()];
  }
  j["peak_load"] = s.peak_load;
  j["peak_displacement"] = s.peak_displacement;
  j["initial_stiffness"] = s.initial_stiffness;
  if (!sim.history().empty()) {
    const auto& last = sim.history().back();
    j["external_work"] = last.external_work;
    j["released_energy"] = last.released_energy;
    j["final_strain_energy"] = last.strain_energy;
    for (std::size_t k = 0; k < last.broken_by_group.size(); ++k)  // the history.csv names
      j[std::string(output::kBrokenByGroupColumns[k])] = last.broken_by_group[k];
  }
  j["completed"] = s.stopped_by_signal == 0;
  output::write_file_atomically(sim.options().output_directory / "summary.json", j.dump(2) + "\n");
}

// ---- VTK snapshots -------------------------------------------------------------------------

VtkOutput::VtkOutput(const Model& model, const std::filesystem::path& directory, bool quiet,
                     const core::Collective* collective)
    : model_(model),
      collective_(collective),
      series_(directory / "vtk" / "series.pvd", !collective || collective->rank() == 0),
      quiet_(quiet) {
  if (model.scene.output.vtk_every > 0) {
    std::error_code ec;
    std::filesystem::create_directories(directory / "vtk", ec);
    if (ec)
      throw InputError("cannot create the VTK directory '" + (directory / "vtk").string() +
                       "': " + ec.message());
    // One process clears them, before any process writes (the caller agrees on this step).
    if (!collective || collective->rank() == 0) remove_stale_temporaries(directory / "vtk");
  }
}

void VtkOutput::restore_series(const std::vector<output::VtkSeries::Entry>& entries) {
  if (model_.scene.output.vtk_every <= 0 && entries.empty()) return;
  std::vector<output::VtkSeries::Entry> present;
  for (const auto& e : entries) {
    std::error_code ec;
    if (std::filesystem::exists(series_.path().parent_path() / e.second, ec)) present.push_back(e);
  }
  if (present.size() != entries.size() && !quiet_)
    std::cerr << "note: " << entries.size() - present.size() << " of the " << entries.size()
              << " snapshots listed in the checkpoint are not in "
              << series_.path().parent_path().string() << "; " << series_.path().filename().string()
              << " lists only those present\n";
  std::error_code ec;
  std::filesystem::create_directories(series_.path().parent_path(), ec);
  series_.set_entries(std::move(present));
}

void VtkOutput::increment_accepted(const Simulation& sim, bool final) {
  const int every = model_.scene.output.vtk_every;
  const int done = sim.state().increment - 1;
  if (every > 0 && (done % every == 0 || final))
    snapshot(sim, done, sim.solver().shell_sums().data());
}

void VtkOutput::finished(const Simulation& sim, const RunSummary&) {
  const int done = sim.state().increment - 1;
  if (model_.scene.output.vtk_every > 0 && done > 0 &&
      (series_.entries().empty() || series_.entries().back().first != done))
    snapshot(sim, done, nullptr);
}

void VtkOutput::snapshot(const Simulation& sim, int done, const double* shell_sums) {
  output::SnapshotStats stats;
  if (collective_) {
    stats = partitioned_snapshot(sim, done, shell_sums);
  } else {
    const auto name = output::snapshot_file_name(done);
    stats = output::write_snapshot(series_.path().parent_path() / name, model_parts(model_),
                                   sim.state().displacement, done, model_.scene.output, shell_sums);
    series_.add(done, name);
  }
  ++snapshots_;
  bytes_ += stats.bytes;
  seconds_ += stats.seconds;
}

output::SnapshotStats VtkOutput::partitioned_snapshot(const Simulation& sim, int done,
                                                      const double* shell_sums) {
  const auto& comm = *collective_;
  const auto directory = series_.path().parent_path();
  // Each step ends with every process knowing whether any failed, so that all stop together
  // (a process that threw alone would leave the others waiting in the next collective call).
  auto agreed = [&](auto&& work, const std::string& elsewhere) {
    std::string error;
    try {
      work();
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "unknown error";
    }
    if (comm.sum(error.empty() ? 0 : 1) > 0) throw RunError(error.empty() ? elsewhere : error);
  };
  const std::string what = "snapshot " + std::to_string(done);
  output::SnapshotStats stats;
  agreed(
      [&] {
        stats = output::write_snapshot(
            directory / output::snapshot_piece_file_name(done, comm.rank()), model_parts(model_),
            sim.state().displacement, done, model_.scene.output, shell_sums);
      },
      "another process could not write its piece of VTK " + what);
  // Every piece is on disk: the .pvtu may name them.
  const auto name = output::partitioned_snapshot_file_name(done);
  agreed(
      [&] {
        if (comm.rank() == 0) {
          std::vector<std::string> pieces;
          for (int r = 0; r < comm.size(); ++r)
            pieces.push_back(output::snapshot_piece_file_name(done, r));
          output::write_pvtu(directory / name, stats.arrays, pieces);
        }
        series_.add(done, name);  // written by process 0 only (series_ was made so)
      },
      "process 0 could not write the .pvtu or the .pvd of VTK " + what);
  return stats;
}

std::string VtkOutput::statistics(double run_seconds) const {
  if (snapshots_ == 0) return {};
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "vtk: %d snapshot(s), %s each%s, %.3f s each, %s of the run time\n", snapshots_,
                megabytes(bytes_ / static_cast<std::uintmax_t>(snapshots_)).c_str(),
                collective_ ? " (process 0's piece)" : "", seconds_ / snapshots_,
                share(seconds_, run_seconds).c_str());
  return buf;
}

// ---- checkpoints and the last good state ---------------------------------------------------

output::ModelIdentity checkpoint_identity(const Model& model, const std::filesystem::path& config,
                                          const output::LatticePart* part) {
  std::ifstream in(config, std::ios::binary);
  if (!in) throw InputError(config.string() + ": cannot open the config file");
  std::ostringstream text;
  text << in.rdbuf();
  if (model.scene.failure.enabled) failure::check_failure_data(failure_inputs(model));
  const auto critical =
      model.scene.failure.enabled ? critical_stretches(model) : std::vector<double>{};
  if (part) return output::identify(model.scene, model_parts(model), text.str(), critical, *part);
  return output::identify(model.scene, model_parts(model), text.str(), critical);
}

CheckpointOutput::CheckpointOutput(const Model& model, output::ModelIdentity identity,
                                   const std::filesystem::path& directory, bool keep_checkpoints,
                                   bool quiet, const VtkOutput& vtk, output::LatticePart part)
    : model_(model),
      identity_(std::move(identity)),
      directory_(directory),
      path_(directory / "checkpoint.h5"),
      keep_(keep_checkpoints),
      quiet_(quiet),
      vtk_(vtk),
      part_(part) {}

void CheckpointOutput::increment_accepted(const Simulation& sim, bool final) {
  const int every = model_.scene.output.checkpoint_every;
  const int done = sim.state().increment - 1;
  bool checkpointed = false;
  if (every > 0 && (done % every == 0 || final)) {
    checkpoint(sim.state(), sim.elapsed(), model_.bonds.state, /*keep=*/true);
    checkpointed = true;
  }
  remember_good_state(sim, checkpointed);
}

void CheckpointOutput::finished(const Simulation& sim, const RunSummary&) {
  if (model_.scene.output.checkpoint_every > 0 && !good_on_disk_)
    checkpoint(sim.state(), sim.elapsed(), model_.bonds.state, /*keep=*/true);
}

void CheckpointOutput::interrupted(const Simulation& sim, const RunSummary&) {
  checkpoint(sim.state(), sim.elapsed(), model_.bonds.state);
  if (!quiet_)
    std::cerr << "stopped by a signal; checkpoint written: " << path_.string() << " (load factor "
              << sim.state().lambda << ", " << sim.state().increment - 1 << " of "
              << model_.scene.increments << " increments done); resume with --restart "
              << path_.string() << "\n";
}

std::string CheckpointOutput::run_failed(const Simulation&) {
  if (good_on_disk_)
    return "the last good state (after increment " + std::to_string(good_.increment - 1) +
           ") is in " + path_.string();
  try {
    checkpoint(good_, good_wall_, good_bonds_);
  } catch (const std::exception& e) {
    return std::string("the last good state could not be checkpointed: ") + e.what();
  }
  return "the last good state (after increment " + std::to_string(good_.increment - 1) +
         ", load factor " + std::to_string(good_.lambda) + ") is checkpointed in " + path_.string();
}

void CheckpointOutput::checkpoint(const RunState& state, double wall,
                                  const std::vector<std::uint8_t>& bonds, bool keep) {
  const auto stats =
      output::write_checkpoint(path_, identity_, state, wall, bonds, vtk_.entries(), part_);
  ++checkpoints_;
  bytes_ += stats.bytes;
  seconds_ += stats.seconds;
  if (keep && keep_) {
    char name[48];
    std::snprintf(name, sizeof name, "checkpoint_%06d.h5", state.increment - 1);
    const auto kept = directory_ / name;
    std::string error;
    if (!part_.distributed() || part_.collective->rank() == 0) {
      try {
        std::error_code ec;
        std::filesystem::remove(kept, ec);
        std::filesystem::create_hard_link(path_, kept, ec);
        if (ec)
          std::filesystem::copy_file(path_, kept,
                                     std::filesystem::copy_options::overwrite_existing);
      } catch (const std::exception& e) {
        if (!part_.distributed()) throw;
        error = e.what();
      }
    }
    // Process 0's copy failed: every process stops alike.
    if (part_.distributed() && part_.collective->sum(error.empty() ? 0 : 1) > 0)
      throw RunError(error.empty() ? "process 0 could not keep " + kept.string() : error);
  }
}

void CheckpointOutput::remember_good_state(const Simulation& sim, bool on_disk) {
  good_on_disk_ = on_disk;
  const auto& s = sim.state();
  // Every field; the per-DOF arrays are released while the checkpoint on disk is this state.
  copy_run_state(s, good_, /*arrays=*/!on_disk);
  good_wall_ = sim.elapsed();
  // History rows are only ever appended between increments: copy the new ones.
  if (good_.history.size() > s.history.size()) good_.history.clear();
  good_.history.insert(good_.history.end(),
                       s.history.begin() + static_cast<std::ptrdiff_t>(good_.history.size()),
                       s.history.end());
  if (on_disk) {  // the checkpoint on disk is this state: release the copies
    std::vector<std::uint8_t>().swap(good_bonds_);
    return;
  }
  good_bonds_ = model_.bonds.state;
}

std::string CheckpointOutput::statistics(double run_seconds) const {
  if (checkpoints_ == 0) return {};
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "checkpoints: %d written, %s each, %.3f s each, %s of the run time\n", checkpoints_,
                megabytes(bytes_ / static_cast<std::uintmax_t>(checkpoints_)).c_str(),
                seconds_ / checkpoints_, share(seconds_, run_seconds).c_str());
  return buf;
}

// ---- profiles ------------------------------------------------------------------------------

void ProfilesOutput::finished(const Simulation& sim, const RunSummary&) {
  const auto& directory = sim.options().output_directory;
  if (const int n = output::write_profiles(directory, sim.model().scene.output.profiles,
                                           model_parts(sim.model()), sim.displacement());
      n > 0 && !sim.options().quiet)
    std::cerr << "profiles: " << n << " file(s) in " << (directory / "profiles").string() << "\n";
}

}  // namespace lpm::app
