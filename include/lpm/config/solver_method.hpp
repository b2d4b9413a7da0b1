#pragma once
// The solver methods (docs/solvers.md) and their names in the config (docs/config.md): one enum
// and one table, read by the parser, its error message, the model summary and the solver factory
// (solver/solver.hpp). In config, the bottom layer that names them, so that the solver layer
// above uses the same type.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lpm::config {

/// adr: adaptive dynamic relaxation. newton_pcg: Newton with Jacobi-preconditioned CG on the
/// exact tangent, ADR as fallback. newton_factor: the same with CG preconditioned by a sparse
/// Cholesky factor of the stiffness. newton_amg: the same with CG preconditioned by one hypre
/// BoomerAMG V-cycle of that stiffness (builds with hypre only). automatic: newton_factor when the
/// build has a sparse factor and it fits in half the available memory, else newton_amg when the
/// build has hypre, else adr; the run driver resolves it (app::resolve_solver_method) before a
/// solver is made.
enum class SolverMethod { adr, newton_pcg, newton_factor, newton_amg, automatic };

struct SolverMethodName {
  SolverMethod method;
  const char* name;  // the value of solver.method
};

/// Every method with its name, in the order the error message lists them.
inline constexpr std::array<SolverMethodName, 5> kSolverMethods{{
    {SolverMethod::adr, "adr"},
    {SolverMethod::newton_pcg, "newton-pcg"},
    {SolverMethod::newton_factor, "newton-factor"},
    {SolverMethod::newton_amg, "newton-amg"},
    {SolverMethod::automatic, "auto"},
}};

inline const char* solver_method_name(SolverMethod method) {
  for (const auto& entry : kSolverMethods)
    if (entry.method == method) return entry.name;
  return "?";
}

inline std::optional<SolverMethod> solver_method_from_name(std::string_view name) {
  for (const auto& entry : kSolverMethods)
    if (name == entry.name) return entry.method;
  return std::nullopt;
}

inline std::vector<std::string> solver_method_names() {
  std::vector<std::string> names;
  for (const auto& entry : kSolverMethods) names.emplace_back(entry.name);
  return names;
}

}  // namespace lpm::config
