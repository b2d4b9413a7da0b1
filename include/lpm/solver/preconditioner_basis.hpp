#pragma once
// What an assembled preconditioner (the factor of newton_factor, the BoomerAMG hierarchy of
// newton_amg) was built from: everything assemble_preconditioner_matrix reads that changes during
// a run. The preconditioner is kept across load steps (docs/solvers.md, "When the factor is
// refreshed"), so a checkpoint stores this record (output::RunState::preconditioner) and a
// restarted run rebuilds the same matrix from it: the same factor or hierarchy, the same
// arithmetic as the uninterrupted run. The rest of the matrix (the pattern, the spring constants,
// the stencil and the shift) comes from the model and the scene, which a restart checks.
#include <cstdint>
#include <vector>

namespace lpm::solver {

/// When the run driver's step start (Solver::refresh_preconditioner) makes an assembled
/// preconditioner stale. `kept`: only when the lattice went from intact to damaged since it was
/// built (its matrix changes kind); otherwise it serves across steps until CG needs many
/// iterations, and a checkpoint stores its basis (PreconditionerBasis). `every_step`: whenever
/// bonds changed since it was built or the lattice is damaged, so the preconditioner of any step
/// is that of the step's starting state (a distributed run: its checkpoint stores no basis).
enum class RefreshPolicy { kept, every_step };

struct PreconditionerBasis {
  enum Kind : std::int8_t {
    /// Nothing to rebuild: none built yet, or stale (the next Newton step builds one from its own
    /// starting state, in a restarted run as in the uninterrupted one).
    none = 0,
    /// The material stiffness at the reference geometry (no bond broken): only the constrained
    /// DOFs matter.
    intact = 1,
    /// The tension-only tangent at `displacement` with the bonds of `bond_state`.
    damaged = 2,
  };
  Kind kind = none;
  /// 1 = identity row (prescribed or frozen), 3 per particle; empty for `none`.
  std::vector<std::uint8_t> constrained;
  /// 3 per particle and one per bond end (bonds::kIntact / kBroken); empty unless `damaged`.
  std::vector<double> displacement;
  std::vector<std::uint8_t> bond_state;
  /// The CG iterations of the first solve with it (-1: none yet) and the iterations beyond that
  /// count summed over the solves since (the refresh rule, AssembledBasis::linear_solve_done).
  std::int64_t first_cg = -1, excess_cg = 0;

  bool operator==(const PreconditionerBasis&) const = default;
};

}  // namespace lpm::solver
