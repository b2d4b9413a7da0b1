#pragma once
// MPI and hypre for the lifetime of a program that may solve with newton_amg
// (solver/amg_preconditioner.hpp): the entry points (src/app/main.cpp, tests/test_main.cpp) hold
// one on their stack, so the library keeps no process-wide state of its own. In a build without
// hypre (CMake option LPM_WITH_HYPRE=OFF) it does nothing. MPI is asked for
// MPI_THREAD_FUNNELED: only the thread that runs the solver calls hypre, outside OpenMP regions.
namespace lpm::solver {

class HypreRuntime {
 public:
  /// Initialises MPI (unless something else already has) and then hypre.
  HypreRuntime(int* argc, char*** argv);
  /// hypre's finalisation, then MPI's if this object initialised it.
  ~HypreRuntime();
  HypreRuntime(const HypreRuntime&) = delete;
  HypreRuntime& operator=(const HypreRuntime&) = delete;

 private:
  bool owns_mpi_ = false;
  bool active_ = false;
};

}  // namespace lpm::solver
