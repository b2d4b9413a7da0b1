// MPI and hypre initialisation held by the entry points (solver/hypre_runtime.hpp).
#include "lpm/solver/hypre_runtime.hpp"

#ifdef LPM_HAVE_HYPRE
#include <HYPRE_utilities.h>
#include <mpi.h>

#include "lpm/core/error.hpp"
#endif

namespace lpm::solver {

#ifdef LPM_HAVE_HYPRE

HypreRuntime::HypreRuntime(int* argc, char*** argv) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      throw RunError("MPI_Init_thread failed (newton-amg needs MPI, docs/solvers.md)");
    owns_mpi_ = true;
  }
  HYPRE_Init();
  active_ = true;
}

HypreRuntime::~HypreRuntime() {
  if (active_) HYPRE_Finalize();
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (owns_mpi_ && !finalised) MPI_Finalize();
}

#else

HypreRuntime::HypreRuntime(int* /*argc*/, char*** /*argv*/) {}
HypreRuntime::~HypreRuntime() = default;

#endif

}  // namespace lpm::solver
