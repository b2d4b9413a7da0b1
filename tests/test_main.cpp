// The test executables' main: doctest's, inside the MPI and hypre lifetime that newton-amg needs
// (solver/hypre_runtime.hpp; nothing in a build without hypre), as the CLI's main holds it.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include "lpm/solver/hypre_runtime.hpp"

int main(int argc, char** argv) {
  lpm::solver::HypreRuntime hypre_runtime(&argc, &argv);
  return doctest::Context(argc, argv).run();
}
