// A fixed number of ADR sweeps of a scene's first increment as a distributed run
// (docs/distributed.md, "Measured"): the part of every process built as lpm-dr builds it
// (app::build_distributed_part), then solver::AdrSolver with the communicator, from u = 0 at the
// first increment's load factor, for --sweeps sweeps (the tolerance is out of reach, so the count
// is exact). Reports per sweep the wall time (the slowest process), the time in the ghost exchange
// and in the block sums, the bytes received per process, and the peak memory per owned particle;
// and the residual after the sweeps, %.17g, which is the same for any number of processes and
// threads. Run it for 1 × 2 and 2 × 1 side by side with bench/mpi_scaling.py. Never run by the
// test suite.
// Usage: mpirun -np N bench_distributed --config FILE [--sweeps 300] [--threads 1] [--json FILE]
#include <mpi.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "lpm/app/distributed_run.hpp"
#include "lpm/solver/adr.hpp"

using namespace lpm;

namespace {
double max_over(double x) {
  double m = 0;
  MPI_Allreduce(&x, &m, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return m;
}

// A field of /proc/self/status in bytes (VmHWM: the peak resident set), 0 if unavailable.
double status_bytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return 1024.0 * std::stod(line.substr(field.size() + 1));
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  int code = 0;
  {
    distributed::Communicator comm(MPI_COMM_WORLD);
    app::RunRequest request;
    std::string json_path;
    std::int64_t sweeps = 300;
    for (int k = 1; k + 1 < argc; k += 2) {
      const std::string flag = argv[k];
      if (flag == "--config") request.config = argv[k + 1];
      if (flag == "--sweeps") sweeps = std::stoll(argv[k + 1]);
      if (flag == "--threads") request.threads = std::stoi(argv[k + 1]);
      if (flag == "--json") json_path = argv[k + 1];
    }
    try {
      const double build_start = MPI_Wtime();
      auto part = app::build_distributed_part(request, comm);
      const double build_seconds = max_over(MPI_Wtime() - build_start);
      const auto& model = part.model;
      solver::AdrSolver adr(model.view(), model.boundary);
      adr.equilibrium().set_collective(&comm);
      std::vector<double> u(3 * model.particles.size(), 0.0);
      solver::RelaxationSettings settings;
      settings.tolerance = 1e-300;  // never reached: exactly `sweeps` sweeps
      settings.max_iterations = sweeps;
      const double load_factor = 1.0 / model.scene.increments;
      MPI_Barrier(MPI_COMM_WORLD);
      const double start = MPI_Wtime();
      const auto stats = adr.relax(u, load_factor, settings, {});
      const double seconds = max_over(MPI_Wtime() - start);
      const double per_sweep = 1.0 / static_cast<double>(stats.iterations + 1);  // + the last pass
      const double owned = static_cast<double>(model.particles.num_owned);
      nlohmann::ordered_json out;
      out["config"] = request.config.string();
      out["ranks"] = comm.size();
      out["threads"] = request.threads;
      out["particles"] = comm.partition().num_particles();
      out["sweeps"] = stats.iterations;
      out["residual_after_sweeps"] = [&] {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.17g", stats.residual);
        return std::string(buf);
      }();
      out["seconds_per_sweep"] = seconds * per_sweep;
      out["exchange_seconds_per_sweep_max"] = max_over(comm.exchange_seconds()) * per_sweep;
      out["block_sum_seconds_per_sweep_max"] = max_over(comm.block_sum_seconds()) * per_sweep;
      out["halo_bytes_per_sweep_max"] = max_over(static_cast<double>(comm.halo_bytes(3)));
      out["owned_particles_max"] = max_over(owned);
      out["ghost_particles_max"] =
          max_over(static_cast<double>(model.particles.size() - model.particles.num_owned));
      out["peak_rss_bytes_per_owned_particle_max"] = max_over(status_bytes("VmHWM") / owned);
      out["build_seconds"] = build_seconds;
      if (comm.rank() == 0) {
        std::printf("%s\n", out.dump(2).c_str());
        if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
      }
    } catch (const std::exception& e) {
      if (comm.rank() == 0) std::fprintf(stderr, "bench_distributed: %s\n", e.what());
      code = 2;
    }
  }
  MPI_Finalize();
  return code;
}
