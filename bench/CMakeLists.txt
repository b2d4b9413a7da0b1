# Benchmarks (issue "Performance"): bench_lpm measures the force kernel, memory, bandwidth and
# relaxation of generated scenes. Never run by the test suite; tools/bench drives it.
add_executable(bench_lpm bench_lpm.cpp)
target_link_libraries(bench_lpm PRIVATE lpm cxxopts::cxxopts lpm_warnings)
# bench_factor: sparse factor sizes and times on laminate-shaped lattices (docs/solvers.md).
add_executable(bench_factor bench_factor.cpp)
target_link_libraries(bench_factor PRIVATE lpm lpm_warnings)
# bench_amg: hypre BoomerAMG against the CHOLMOD factor as CG's preconditioner (docs/solvers.md);
# it needs both.
if(LPM_WITH_HYPRE AND LPM_WITH_CHOLMOD)
  add_executable(bench_amg bench_amg.cpp)
  target_link_libraries(bench_amg PRIVATE lpm hypre::hypre lpm_warnings)
  # Only MPI's C API is called: keep OpenMPI's/MPICH's C++ bindings (and their library) out.
  target_compile_definitions(bench_amg PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
# bench_halo: the engine's ghost exchange against PETSc DMDA's on the same grid
# (docs/distributed.md). Needs LPM_WITH_MPI and Debian petsc-dev (tools/setup mpi).
if(LPM_WITH_MPI)
  # bench_distributed: ADR sweeps per second of a distributed run (bench/mpi_scaling.py).
  add_executable(bench_distributed bench_distributed.cpp)
  target_link_libraries(bench_distributed PRIVATE lpm lpm_warnings)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(PETSC QUIET IMPORTED_TARGET PETSc)
  endif()
  if(PETSC_FOUND)
    add_executable(bench_halo bench_halo.cpp)
    target_link_libraries(bench_halo PRIVATE lpm PkgConfig::PETSC lpm_warnings)
  else()
    message(STATUS "petsc-dev not found: bench_halo is not built")
  endif()
endif()
