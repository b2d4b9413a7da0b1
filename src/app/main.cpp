// lpm-dr: the command-line front end (docs/cli.md "Command line"). Everything physical lives in the
// library; this file parses flags, maps errors to exit codes and forwards signals.
#include <omp.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cxxopts.hpp>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "lpm/app/model.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/output/atomic_file.hpp"
#include "lpm/output/checkpoint.hpp"
#include "lpm/output/profiles.hpp"
#include "lpm/output/snapshot.hpp"
#include "lpm/output/vtk.hpp"

namespace {

// The only process-wide state: what a signal handler may touch.
std::atomic<int> g_stop_signal{0};

extern "C" void on_signal(int signal_number) {
  g_stop_signal.store(signal_number);
}

constexpr int kMaxThreads = 4096;

// --validate creates nothing: check that the output directory exists and is writable, or that
// its nearest existing ancestor is a writable directory (a run would create the rest).
void check_output_directory(const std::filesystem::path& directory, const std::string& what) {
  std::error_code ec;
  std::filesystem::path p = directory;
  while (!p.empty() && !std::filesystem::exists(p, ec)) p = p.parent_path();
  if (p.empty()) p = ".";
  if (!std::filesystem::is_directory(p, ec))
    throw lpm::InputError(what + ": cannot create directory '" + directory.string() + "': '" +
                          p.string() + "' is not a directory");
  if (::access(p.c_str(), W_OK | X_OK) != 0)
    throw lpm::InputError(what + ": cannot create directory '" + directory.string() + "': '" +
                          p.string() + "' is not writable");
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw lpm::InputError(path.string() + ": cannot open the config file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Temporaries of lpm-dr's atomic writes (NAME.tmp.PID) left behind by a process that was killed
// (SIGKILL, power loss) are removed when that process no longer exists.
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

std::string megabytes(std::uintmax_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

// Checkpoints and VTK snapshots of a run (docs/cli.md: vtk/, checkpoint.h5; --restart).
class RunOutput {
 public:
  RunOutput(const lpm::app::Model& model, lpm::io::ModelIdentity identity,
            std::filesystem::path directory, bool keep_checkpoints, bool quiet)
      : model_(model),
        identity_(std::move(identity)),
        directory_(std::move(directory)),
        checkpoint_path_(directory_ / "checkpoint.h5"),
        series_(directory_ / "vtk" / "series.pvd"),
        keep_(keep_checkpoints),
        quiet_(quiet) {
    const auto& out = model.scene.output;
    if (out.vtk_every > 0) {
      std::error_code ec;
      std::filesystem::create_directories(directory_ / "vtk", ec);
      if (ec)
        throw lpm::InputError("cannot create the VTK directory '" + (directory_ / "vtk").string() +
                              "': " + ec.message());
      remove_stale_temporaries(directory_ / "vtk");
    }
    remove_stale_temporaries(directory_);
  }

  /// After a restart: the .pvd lists the snapshots written up to the checkpoint (those present).
  void restore_series(const std::vector<lpm::io::VtkSeries::Entry>& entries) {
    if (model_.scene.output.vtk_every <= 0 && entries.empty()) return;
    std::vector<lpm::io::VtkSeries::Entry> present;
    for (const auto& e : entries) {
      std::error_code ec;
      if (std::filesystem::exists(series_.path().parent_path() / e.second, ec))
        present.push_back(e);
    }
    if (present.size() != entries.size() && !quiet_)
      std::cerr << "note: " << entries.size() - present.size() << " of the " << entries.size()
                << " snapshots listed in the checkpoint are not in "
                << series_.path().parent_path().string() << "; "
                << series_.path().filename().string() << " lists only those present\n";
    std::error_code ec;
    std::filesystem::create_directories(series_.path().parent_path(), ec);
    series_.set_entries(std::move(present));
  }

  /// Called after every accepted increment.
  void on_increment(const lpm::app::Simulation& sim, bool final) {
    const auto& out = model_.scene.output;
    const int done = sim.state().increment - 1;
    if (out.vtk_every > 0 && (done % out.vtk_every == 0 || final))
      snapshot(sim, done, sim.relaxation().shell_sums().data());
    bool checkpointed = false;
    if (out.checkpoint_every > 0 && (done % out.checkpoint_every == 0 || final)) {
      checkpoint(sim.state(), sim.elapsed(), model_.bonds.state, /*keep=*/true);
      checkpointed = true;
    }
    remember_good_state(sim, checkpointed);
  }

  /// The run ended normally: make sure the last state has its snapshot and checkpoint (a restart
  /// from a finished run's checkpoint runs no increment).
  void at_end(const lpm::app::Simulation& sim) {
    const auto& out = model_.scene.output;
    const int done = sim.state().increment - 1;
    if (out.vtk_every > 0 && done > 0 &&
        (series_.entries().empty() || series_.entries().back().first != done))
      snapshot(sim, done, nullptr);
    if (out.checkpoint_every > 0 && !good_on_disk_)
      checkpoint(sim.state(), sim.elapsed(), model_.bonds.state, /*keep=*/true);
  }

  /// SIGINT/SIGTERM: the simulation rolled back to its last accepted (sub-)step.
  void on_signal(const lpm::app::Simulation& sim) {
    checkpoint(sim.state(), sim.elapsed(), model_.bonds.state);
    if (!quiet_)
      std::cerr << "stopped by a signal; checkpoint written: " << checkpoint_path_.string()
                << " (load factor " << sim.state().lambda << ", " << sim.state().increment - 1
                << " of " << model_.scene.increments << " increments done); resume with --restart "
                << checkpoint_path_.string() << "\n";
  }

  /// A RunError: checkpoint the last accepted increment (the simulation's own state is that of
  /// the failed step). Returns a note for the error message.
  std::string on_failure() {
    if (good_on_disk_)
      return "the last good state (after increment " + std::to_string(good_.increment - 1) +
             ") is in " + checkpoint_path_.string();
    try {
      checkpoint(good_, good_wall_, good_bonds_);
    } catch (const std::exception& e) {
      return std::string("the last good state could not be checkpointed: ") + e.what();
    }
    return "the last good state (after increment " + std::to_string(good_.increment - 1) +
           ", load factor " + std::to_string(good_.lambda) + ") is checkpointed in " +
           checkpoint_path_.string();
  }

  /// The state a run starts from is good, too.
  void remember_start(const lpm::app::Simulation& sim) { remember_good_state(sim, false); }

  void print_statistics(double run_seconds) const {
    auto share = [&](double s) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f%%", run_seconds > 0 ? 100.0 * s / run_seconds : 0.0);
      return std::string(buf);
    };
    if (snapshots_ > 0)
      std::printf("vtk: %d snapshot(s), %s each, %.3f s each, %s of the run time\n", snapshots_,
                  megabytes(snapshot_bytes_ / static_cast<std::uintmax_t>(snapshots_)).c_str(),
                  snapshot_seconds_ / snapshots_, share(snapshot_seconds_).c_str());
    if (checkpoints_ > 0)
      std::printf("checkpoints: %d written, %s each, %.3f s each, %s of the run time\n",
                  checkpoints_,
                  megabytes(checkpoint_bytes_ / static_cast<std::uintmax_t>(checkpoints_)).c_str(),
                  checkpoint_seconds_ / checkpoints_, share(checkpoint_seconds_).c_str());
  }

 private:
  void snapshot(const lpm::app::Simulation& sim, int done, const double* shell_sums) {
    const auto name = lpm::io::snapshot_file_name(done);
    const auto stats =
        lpm::io::write_snapshot(series_.path().parent_path() / name, lpm::app::model_parts(model_),
                                sim.state().displacement, done, model_.scene.output, shell_sums);
    series_.add(done, name);
    ++snapshots_;
    snapshot_bytes_ += stats.bytes;
    snapshot_seconds_ += stats.seconds;
  }

  // `keep`: also keep it as checkpoint_NNNNNN.h5 (periodic checkpoints only, so a kept file is
  // always the state after whole increments).
  void checkpoint(const lpm::app::RunState& state, double wall,
                  const std::vector<std::uint8_t>& bonds, bool keep = false) {
    const auto stats = lpm::io::write_checkpoint(checkpoint_path_, identity_, state, wall, bonds,
                                                 series_.entries());
    ++checkpoints_;
    checkpoint_bytes_ += stats.bytes;
    checkpoint_seconds_ += stats.seconds;
    if (keep && keep_) {
      char name[48];
      std::snprintf(name, sizeof name, "checkpoint_%06d.h5", state.increment - 1);
      const auto kept = directory_ / name;
      std::error_code ec;
      std::filesystem::remove(kept, ec);
      std::filesystem::create_hard_link(checkpoint_path_, kept, ec);
      if (ec)
        std::filesystem::copy_file(checkpoint_path_, kept,
                                   std::filesystem::copy_options::overwrite_existing);
    }
  }

  // What a checkpoint after a RunError needs: the state after the last accepted increment. Not
  // copied while the checkpoint on disk already is that state.
  void remember_good_state(const lpm::app::Simulation& sim, bool on_disk) {
    good_on_disk_ = on_disk;
    const auto& s = sim.state();
    // Every field; the per-DOF arrays are released while the checkpoint on disk is this state.
    lpm::app::copy_run_state(s, good_, /*arrays=*/!on_disk);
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

  const lpm::app::Model& model_;
  lpm::io::ModelIdentity identity_;
  std::filesystem::path directory_, checkpoint_path_;
  lpm::io::VtkSeries series_;
  bool keep_, quiet_;
  lpm::app::RunState good_;
  std::vector<std::uint8_t> good_bonds_;
  double good_wall_ = 0;
  bool good_on_disk_ = false;
  int snapshots_ = 0, checkpoints_ = 0;
  std::uintmax_t snapshot_bytes_ = 0, checkpoint_bytes_ = 0;
  double snapshot_seconds_ = 0, checkpoint_seconds_ = 0;
};

// Read a checkpoint for --restart and check it against the model; InputError (exit 2) otherwise.
lpm::io::Checkpoint load_restart(const std::filesystem::path& path, const lpm::app::Model& model,
                                 const lpm::io::ModelIdentity& identity) {
  try {
    auto c = lpm::io::read_checkpoint(path);  // missing, truncated, corrupted, not a checkpoint
    lpm::io::check_compatible(c, identity, path);  // foreign scene, edited model, other version
    lpm::io::check_bond_states(lpm::app::model_parts(model), c.bond_state, path);
    return c;
  } catch (const lpm::InputError& e) {
    throw lpm::InputError(std::string("--restart: ") + e.what());
  }
}

int run(int argc, char** argv) {
  cxxopts::Options options("lpm-dr",
                           "Nonlocal lattice particle model for laminated composite plates");
  options.add_options()("c,config", "scene config (JSON)", cxxopts::value<std::string>())(
      "t,threads", "OpenMP threads (default: all cores)", cxxopts::value<std::string>())(
      "o,output", "output directory (overrides output.directory)", cxxopts::value<std::string>())(
      "r,restart", "resume from a checkpoint", cxxopts::value<std::string>())(
      "keep-checkpoints",
      "also keep every checkpoint as checkpoint_NNNNNN.h5 (NNNNNN = increments done)")(
      "validate", "check the scene, print the model summary, run nothing")(
      "q,quiet", "no progress line")("version", "print the version")("h,help", "print this help");
  cxxopts::ParseResult args;
  try {
    args = options.parse(argc, argv);
  } catch (const cxxopts::exceptions::exception& e) {
    throw lpm::InputError(std::string("command line: ") + e.what() + " (see lpm-dr --help)");
  }
  if (!args.unmatched().empty()) {
    throw lpm::InputError("command line: unexpected argument '" + args.unmatched().front() +
                          "' (see lpm-dr --help)");
  }
  if (args.count("help")) {
    std::cout << options.help() << std::endl;
    return 0;
  }
  if (args.count("version")) {
    std::cout << "lpm-dr " << LPM_VERSION << std::endl;
    return 0;
  }
  if (!args.count("config"))
    throw lpm::InputError("command line: --config FILE is required (see lpm-dr --help)");

  int threads = omp_get_num_procs();
  if (args.count("threads")) {
    const std::string text = args["threads"].as<std::string>();
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), threads);
    if (ec != std::errc() || end != text.data() + text.size() || threads < 1 ||
        threads > kMaxThreads)
      throw lpm::InputError("command line: --threads expects a whole number from 1 to " +
                            std::to_string(kMaxThreads) + ", got '" + text + "'");
  }
  omp_set_num_threads(threads);

  const std::string config = args["config"].as<std::string>();
  const auto scene = lpm::io::load_scene(config);
  auto model = [&] {
    try {
      return lpm::app::build_model(scene);
    } catch (const lpm::InputError& e) {  // name the file, as the parser's messages do
      throw lpm::InputError(config + ": " + e.what());
    }
  }();
  const bool quiet = args.count("quiet") > 0;
  const std::filesystem::path output_directory =
      args.count("output") ? std::filesystem::path(args["output"].as<std::string>())
                           : scene.output.directory;
  const std::string output_what = args.count("output") ? "--output" : config + ": output.directory";
  if (args.count("validate")) {
    check_output_directory(output_directory, output_what);
    std::cout << lpm::app::describe_model(model);
    std::cout << lpm::app::describe_solver(model);
    if (args.count("restart")) {  // check the checkpoint against the scene, too
      const std::filesystem::path path = args["restart"].as<std::string>();
      if (scene.failure.enabled) lpm::failure::check_failure_data(lpm::app::failure_inputs(model));
      const auto critical =
          scene.failure.enabled ? lpm::app::critical_stretches(model) : std::vector<double>{};
      const auto checkpoint = load_restart(
          path, model,
          lpm::io::identify(scene, lpm::app::model_parts(model), read_text(config), critical));
      std::cout << "ok: checkpoint " << path.string() << " belongs to this scene ("
                << checkpoint.state.increment - 1 << " of " << scene.increments
                << " increments done, load factor " << checkpoint.state.lambda << ", "
                << checkpoint.state.history.size() << " history rows)\n";
    }
    std::cout << "ok: the scene is valid\n";
    return 0;
  }
  lpm::io::ensure_writable_directory(output_directory, output_what);  // before any work
  if (!quiet)
    for (const auto& w : model.warnings) std::cerr << "warning: " << w << "\n";

  lpm::app::RunOptions run_options;
  run_options.output_directory = output_directory;
  run_options.threads = threads;
  run_options.quiet = quiet;
  run_options.stop_signal = &g_stop_signal;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  lpm::app::Simulation simulation(model, run_options);
  const auto critical =
      scene.failure.enabled ? lpm::app::critical_stretches(model) : std::vector<double>{};
  const auto identity =
      lpm::io::identify(scene, lpm::app::model_parts(model), read_text(config), critical);
  RunOutput output(model, identity, output_directory, args.count("keep-checkpoints") > 0, quiet);
  if (args.count("restart")) {
    const std::filesystem::path path = args["restart"].as<std::string>();
    auto checkpoint = load_restart(path, model, identity);
    if (!quiet)
      std::cerr << "resuming from " << path.string() << ": " << checkpoint.state.increment - 1
                << " of " << scene.increments << " increments done, load factor "
                << checkpoint.state.lambda << ", " << checkpoint.state.history.size()
                << " history rows\n";
    // Into the existing buffer: the simulation's lattice view points at it.
    std::copy(checkpoint.bond_state.begin(), checkpoint.bond_state.end(),
              model.bonds.state.begin());
    simulation.restore(std::move(checkpoint.state));
    output.restore_series(checkpoint.vtk_entries);
  }
  simulation.on_increment = [&output](const lpm::app::Simulation& sim, bool final) {
    output.on_increment(sim, final);
  };
  output.remember_start(simulation);

  lpm::app::RunSummary summary;
  try {
    summary = simulation.run();
  } catch (const lpm::RunError& e) {
    throw lpm::RunError(std::string(e.what()) + "\n" + output.on_failure());
  }
  if (summary.stopped_by_signal != 0) {
    output.on_signal(simulation);
  } else {
    output.at_end(simulation);
    if (const int n =
            lpm::io::write_profiles(output_directory, scene.output.profiles,
                                    lpm::app::model_parts(model), simulation.displacement());
        n > 0 && !quiet)
      std::cerr << "profiles: " << n << " file(s) in " << (output_directory / "profiles").string()
                << "\n";
  }
  std::printf("%s: %zu particles, %d rows, %lld iterations, %.2f s\n", scene.title.c_str(),
              model.particles.size(), summary.rows,
              static_cast<long long>(summary.total_iterations), summary.wall_seconds);
  std::printf("peak load %.6g at displacement %.6g; initial stiffness %.6g; broken bonds %lld\n",
              summary.peak_load, summary.peak_displacement, summary.initial_stiffness,
              static_cast<long long>(summary.broken_bonds));
  output.print_statistics(simulation.elapsed() - simulation.state().wall_offset);
  std::printf("output: %s\n", run_options.output_directory.string().c_str());
  if (summary.stopped_by_signal == SIGINT) return 130;
  if (summary.stopped_by_signal == SIGTERM) return 143;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const lpm::InputError& e) {
    std::cerr << "lpm-dr: error: " << e.what() << std::endl;
    return 2;
  } catch (const lpm::RunError& e) {
    std::cerr << "\nlpm-dr: run failed: " << e.what() << std::endl;
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "lpm-dr: run failed: out of memory" << std::endl;
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "lpm-dr: internal error: " << e.what() << std::endl;
    return 1;
  }
}
