// lpm-dr: the command-line front end (docs/cli.md "Command line"). Everything else lives in the
// library (app/run.hpp runs a scene with its outputs); this file parses flags into a request,
// maps errors to exit codes, forwards signals and holds MPI and hypre for newton-amg
// (solver/hypre_runtime.hpp; nothing in a build without hypre).
#include <omp.h>

#include <atomic>
#include <charconv>
#include <csignal>
#include <cxxopts.hpp>
#include <iostream>

#include "lpm/app/run.hpp"
#include "lpm/core/error.hpp"
#include "lpm/solver/hypre_runtime.hpp"
#ifdef LPM_WITH_MPI
#include "lpm/app/distributed_run.hpp"
#endif

namespace {

// The only process-wide state: what a signal handler may touch.
std::atomic<int> g_stop_signal{0};

extern "C" void on_signal(int signal_number) {
  g_stop_signal.store(signal_number);
}

constexpr int kMaxThreads = 4096;

// The MPI build (LPM_WITH_MPI, docs/distributed.md) runs every scene as a distributed run on the
// processes of mpirun (one, without it); the default build has no communicator.
#ifdef LPM_WITH_MPI
using Communicator = lpm::distributed::Communicator;
#else
struct Communicator {
  int rank() const { return 0; }
};
#endif

int run(int argc, char** argv, [[maybe_unused]] Communicator* comm) {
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
  const bool speaker = !comm || comm->rank() == 0;
  if (args.count("help")) {
    if (speaker) std::cout << options.help() << std::endl;
    return 0;
  }
  if (args.count("version")) {
    if (speaker) std::cout << "lpm-dr " << LPM_VERSION << std::endl;
    return 0;
  }
  if (!args.count("config"))
    throw lpm::InputError("command line: --config FILE is required (see lpm-dr --help)");
  // Held until the run's end; --help and --version above do without (MPI's start-up takes ~0.6 s).
  lpm::solver::HypreRuntime hypre_runtime(&argc, &argv);

  int threads = omp_get_num_procs();
  if (args.count("threads")) {
    const std::string text = args["threads"].as<std::string>();
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), threads);
    if (ec != std::errc() || end != text.data() + text.size() || threads < 1 ||
        threads > kMaxThreads)
      throw lpm::InputError("command line: --threads expects a whole number from 1 to " +
                            std::to_string(kMaxThreads) + ", got '" + text + "'");
  }
  lpm::app::RunRequest request;
  request.config = args["config"].as<std::string>();
  request.threads = threads;
  if (args.count("output")) request.output = args["output"].as<std::string>();
  if (args.count("restart")) request.restart = args["restart"].as<std::string>();
  request.keep_checkpoints = args.count("keep-checkpoints") > 0;
  request.quiet = args.count("quiet") > 0;
#ifdef LPM_WITH_MPI
  if (comm) {
    if (args.count("validate")) {
      lpm::app::validate_distributed(request, *comm, std::cout);
      return 0;
    }
    // The handlers only set the flag; the processes agree on it at the end of each increment
    // (Simulation::run), so a signal that reaches some of them first still stops all together.
    request.stop_signal = &g_stop_signal;
    request.on_ready = [] {
      std::signal(SIGINT, on_signal);
      std::signal(SIGTERM, on_signal);
    };
    const auto summary = lpm::app::run_distributed(request, *comm, std::cout);
    if (summary.stopped_by_signal == SIGINT) return 130;
    if (summary.stopped_by_signal == SIGTERM) return 143;
    return 0;
  }
#endif
  if (args.count("validate")) {
    lpm::app::validate_scene(request, std::cout);
    return 0;
  }
  request.stop_signal = &g_stop_signal;
  request.on_ready = [] {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
  };
  const auto summary = lpm::app::run_scene(request, std::cout);
  if (summary.stopped_by_signal == SIGINT) return 130;
  if (summary.stopped_by_signal == SIGTERM) return 143;
  return 0;
}

int run_and_report(int argc, char** argv, Communicator* comm) {
  // Bad input is agreed by every process of a distributed run (the same message everywhere):
  // process 0 prints it, all exit 2.
  const bool speaker = !comm || comm->rank() == 0;
  try {
    return run(argc, argv, comm);
  } catch (const lpm::InputError& e) {
    if (speaker) std::cerr << "lpm-dr: error: " << e.what() << std::endl;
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

}  // namespace

int main(int argc, char** argv) {
#ifdef LPM_WITH_MPI
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);  // OpenMP threads never call MPI
  int code = 0;
  {
    Communicator comm(MPI_COMM_WORLD);
    code = run_and_report(argc, argv, &comm);
    // A run error may be this process's alone (an output rank 0 could not write): the others
    // would wait for it in a collective, so end them all.
    if (code == 1 && comm.size() > 1) MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return code;
#else
  return run_and_report(argc, argv, nullptr);
#endif
}
