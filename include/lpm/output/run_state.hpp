#pragma once
// The run state: the record the run driver (app::Simulation) evolves and a checkpoint stores
// (output/checkpoint.hpp). It sits in output, below the driver, because the checkpoint writes and
// reads it field by field; the driver includes it from above.
#include <cstdint>
#include <vector>

#include "lpm/output/history.hpp"
#include "lpm/output/record.hpp"
#include "lpm/solver/preconditioner_basis.hpp"

namespace lpm::output {

/// Everything that evolves during a run (besides the bond states, which live in the bond table).
/// A checkpoint stores exactly this, taken between increments, so a resumed run repeats the
/// same arithmetic as an uninterrupted one.
struct RunState {
  int increment = 1;         // next increment to work on (1-based)
  double lambda = 0;         // last converged load factor
  double lambda_before = 0;  // the converged load factor before it (for extrapolation)
  int cut_level = 0;         // current sub-step = one increment / 2^cut_level
  double external_work = 0;
  double released_energy = 0;
  std::int64_t total_iterations = 0;
  double wall_offset = 0;  // wall time spent before a restart
  bool finished = false;   // stopped by the load-drop criterion
  std::vector<double> displacement, displacement_before;
  std::vector<HistoryRow> history;
  // What the Newton methods' assembled preconditioner (factor or AMG) in use at the end of the
  // last accepted step was built from: it is kept across steps, so a restarted run rebuilds it
  // from this record (solver/preconditioner_basis.hpp). Taken at every accepted step; an undone
  // step restores the one of its start with the rest of the state.
  solver::PreconditionerBasis preconditioner;

  /// The one list of the fields (output/record.hpp): checkpoint datasets state/<name> (scalars and
  /// per-DOF arrays), <name>/ (the history rows, output::HistoryRow's list) and preconditioner/
  /// (kind, constrained, displacement, bond_state), the copies of
  /// app::Simulation::begin_step/undo_step and of the last good state (app::CheckpointOutput).
  template <class F>
  static constexpr void for_each_field(F&& f) {
    using S = RunState;
    f(Field<S, int>{"increment", &S::increment});
    f(Field<S, double>{"lambda", &S::lambda});
    f(Field<S, double>{"lambda_before", &S::lambda_before});
    f(Field<S, int>{"cut_level", &S::cut_level});
    f(Field<S, double>{"external_work", &S::external_work});
    f(Field<S, double>{"released_energy", &S::released_energy});
    f(Field<S, std::int64_t>{"total_iterations", &S::total_iterations});
    f(Field<S, double>{"wall_seconds", &S::wall_offset});  // written as the wall time so far
    f(Field<S, bool>{"finished", &S::finished});
    f(Field<S, std::vector<double>>{"displacement", &S::displacement});
    f(Field<S, std::vector<double>>{"displacement_before", &S::displacement_before});
    f(Field<S, std::vector<HistoryRow>>{"history", &S::history});
    f(Field<S, solver::PreconditionerBasis>{"preconditioner", &S::preconditioner});
  }
};
static_assert(field_count<RunState>() == aggregate_arity<RunState>(),
              "every RunState member must be listed in RunState::for_each_field");

}  // namespace lpm::output
