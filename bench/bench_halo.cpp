// The ghost exchange of a distributed run, two ways on the same grid and processes
// (docs/distributed.md, "Why the engine's own slabs and not PETSc DMDA"): (a) the engine's
// decomposition (distributed/partition.hpp: the particle order cut into whole reduction blocks,
// a two-plane margin, contiguous slices sent without packing) and (b) PETSc's DMDA for the same
// nx × ny × nz grid, 3 DOF, box stencil of width 2, DMGlobalToLocal. Reports per exchange the time
// (median of the repetitions, after a barrier), the bytes received per process and the process
// grid, and for DMDA how many of the engine's reduction blocks its ownership boxes split, i.e.
// whether a fixed-order sum over them could reproduce the serial one. Side by side in one run.
// Measures only; never run by the test suite.
// Usage: mpirun -np 2 bench_halo --config FILE [--repeats 200] [--json FILE]
#include <mpi.h>
#include <petscdmda.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "lpm/config/scene.hpp"
#include "lpm/core/reduce.hpp"
#include "lpm/distributed/communicator.hpp"
#include "lpm/distributed/partition.hpp"
#include "lpm/lattice/lattice.hpp"

using namespace lpm;

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The largest of every process's value.
double max_over(double x) {
  double m = 0;
  MPI_Allreduce(&x, &m, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return m;
}
}  // namespace

int main(int argc, char** argv) {
  std::string config_path, json_path;
  int repeats = 200;
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string flag = argv[k];
    if (flag == "--config") config_path = argv[k + 1];
    if (flag == "--repeats") repeats = std::stoi(argv[k + 1]);
    if (flag == "--json") json_path = argv[k + 1];
  }
  // PETSc reads only its own options; ours are skipped by name above.
  PetscInitialize(nullptr, nullptr, nullptr, nullptr);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const auto scene = config::load_scene(config_path);
  std::vector<lattice::PlyLayers> layers;
  std::vector<double> thickness;
  std::vector<std::string> warnings;
  for (const auto& ply : scene.plies) thickness.push_back(ply.thickness);
  const auto grid =
      lattice::make_grid(scene.radius, scene.length, scene.width, thickness, layers, warnings);
  nlohmann::ordered_json out;
  out["config"] = config_path;
  out["grid"] = {grid.nx, grid.ny, grid.nz};
  out["processes"] = size;
  out["repeats"] = repeats;

  // (a) the engine's slabs.
  distributed::Communicator comm(MPI_COMM_WORLD);
  comm.set_partition(distributed::make_partition(lattice::particles_per_plane(grid, scene.cutouts),
                                                 lattice::slowest_axis(grid), size));
  const auto layout = distributed::local_layout(comm.partition(), rank);
  std::vector<double> u(3 * static_cast<std::size_t>(layout.num_particles()), 1.0);
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = now();
    comm.exchange_ghosts(u.data(), 3);
    times.push_back(now() - t0);
  }
  auto& engine = out["engine_slabs"];
  engine["particles"] = comm.partition().num_particles();
  engine["owned_on_rank0"] = layout.owned.size();
  engine["ghosts_on_rank0"] = layout.num_particles() - layout.owned.size();
  engine["bytes_received_max"] = max_over(static_cast<double>(comm.halo_bytes(3)));
  engine["seconds_per_exchange_median_max"] = max_over(median(times));
  engine["split_reduction_blocks"] = 0;  // by construction (distributed/partition.hpp)

  // (b) PETSc DMDA, the same box grid (hole sites included: a DMDA is dense).
  DM da;
  DMDACreate3d(MPI_COMM_WORLD, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE,
               DMDA_STENCIL_BOX, grid.nx, grid.ny, grid.nz, PETSC_DECIDE, PETSC_DECIDE,
               PETSC_DECIDE, 3, 2, nullptr, nullptr, nullptr, &da);
  DMSetUp(da);
  Vec global, local;
  DMCreateGlobalVector(da, &global);
  DMCreateLocalVector(da, &local);
  VecSet(global, 1.0);
  PetscInt m = 0, np = 0, p = 0;
  DMDAGetInfo(da, nullptr, nullptr, nullptr, nullptr, &m, &np, &p, nullptr, nullptr, nullptr,
              nullptr, nullptr, nullptr);
  PetscInt xs, ys, zs, xm, ym, zm, gxs, gys, gzs, gxm, gym, gzm;
  DMDAGetCorners(da, &xs, &ys, &zs, &xm, &ym, &zm);
  DMDAGetGhostCorners(da, &gxs, &gys, &gzs, &gxm, &gym, &gzm);
  times.clear();
  for (int r = 0; r < repeats; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = now();
    DMGlobalToLocalBegin(da, global, INSERT_VALUES, local);
    DMGlobalToLocalEnd(da, global, INSERT_VALUES, local);
    times.push_back(now() - t0);
  }
  const double ghost_sites = static_cast<double>(gxm * gym * gzm - xm * ym * zm);
  // Which of the engine's reduction blocks (in lattice::fill_specimen's order) hold sites of more
  // than one DMDA owner: a fixed-order sum could not keep those blocks whole on one process.
  const PetscInt *lx = nullptr, *ly = nullptr, *lz = nullptr;
  DMDAGetOwnershipRanges(da, &lx, &ly, &lz);
  auto owners = [](const PetscInt* l, PetscInt parts, int length) {
    std::vector<int> o;
    for (PetscInt q = 0; q < parts; ++q)
      for (PetscInt k = 0; k < l[q]; ++k) o.push_back(static_cast<int>(q));
    o.resize(static_cast<std::size_t>(length));
    return o;
  };
  const auto ox = owners(lx, m, grid.nx), oy = owners(ly, np, grid.ny), oz = owners(lz, p, grid.nz);
  const auto whole = lattice::fill_specimen(grid, layers, scene.cutouts);
  std::size_t split = 0, blocks = 0;
  for (std::size_t lo = 0; lo < whole.size(); lo += core::kReductionBlock, ++blocks) {
    std::set<int> seen;
    for (std::size_t i = lo; i < std::min(whole.size(), lo + core::kReductionBlock); ++i) {
      const auto* s = &whole.site[3 * i];
      seen.insert(ox[static_cast<std::size_t>(s[0])] +
                  static_cast<int>(m) *
                      (oy[static_cast<std::size_t>(s[1])] +
                       static_cast<int>(np) * oz[static_cast<std::size_t>(s[2])]));
    }
    split += seen.size() > 1;
  }
  auto& dmda = out["petsc_dmda"];
  dmda["process_grid"] = {m, np, p};
  dmda["owned_sites_on_rank0"] = xm * ym * zm;
  dmda["ghost_sites_on_rank0"] = ghost_sites;
  dmda["bytes_received_max"] = max_over(ghost_sites * 3 * sizeof(PetscScalar));
  dmda["seconds_per_exchange_median_max"] = max_over(median(times));
  dmda["split_reduction_blocks"] = split;
  dmda["reduction_blocks"] = blocks;
  VecDestroy(&local);
  VecDestroy(&global);
  DMDestroy(&da);
  if (rank == 0) {
    std::printf("%s\n", out.dump(2).c_str());
    if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  }
  PetscFinalize();
  return 0;
}
