#include "lpm/solver/preconditioner.hpp"

#include <algorithm>

#include "lpm/core/reduce.hpp"

namespace lpm::solver {

void DiagonalPreconditioner::apply(const Equilibrium& equilibrium, const std::vector<double>& r,
                                   std::vector<double>& z) {
  const auto& inverse_mass = equilibrium.inverse_masses();
  const auto m = static_cast<std::ptrdiff_t>(3 * equilibrium.num_particles());
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
  for (std::ptrdiff_t k = 0; k < m; ++k)
    z[k] = equilibrium.is_free(static_cast<std::size_t>(k)) ? r[k] * inverse_mass[k] : 0.0;
}

namespace {
// A small shift keeps the matrix definite when broken bonds leave mechanisms that the fragment
// search does not freeze (e.g. fibre chains of a cracked 90° ply held by normal bonds only:
// sliding is resisted only at second order). It depends on the constants only (reproducible).
void shift_free_diagonals(const Equilibrium& equilibrium, double shift,
                          const std::vector<std::uint8_t>& constrained, BlockSparseMatrix& K) {
  const double diagonal_shift = shift * equilibrium.max_spring_constant();
  for (std::size_t i = 0; i < equilibrium.num_particles(); ++i) {
    double* block = &K.value[9 * static_cast<std::size_t>(K.find(i, static_cast<std::int32_t>(i)))];
    for (int r = 0; r < 3; ++r)
      if (!constrained[3 * i + r]) block[4 * r] += diagonal_shift;
  }
}
}  // namespace

bool assemble_preconditioner_matrix(Equilibrium& equilibrium, const std::vector<double>& u,
                                    double shift, std::vector<std::uint8_t>& constrained,
                                    BlockSparseMatrix& K) {
  const auto& view = equilibrium.view();
  const std::size_t n = equilibrium.num_particles();
  const core::Collective* collective = equilibrium.collective();
  constrained.resize(3 * equilibrium.num_stored());
  for (std::size_t k = 0; k < 3 * n; ++k) constrained[k] = !equilibrium.is_free(k);
  if (collective) {
    // A distributed run: a row of an owned particle has columns of ghosts (one hop for the local
    // stencil, two for the tangent), whose constraints their owners know (a ghost's mass is not
    // stored here). Once per set-up, not per iteration.
    std::vector<double> flags(constrained.size(), 0.0);
    for (std::size_t k = 0; k < 3 * n; ++k) flags[k] = constrained[k];
    collective->exchange_ghosts(flags.data(), 3);
    for (std::size_t k = 3 * n; k < flags.size(); ++k) constrained[k] = flags[k] != 0.0;
  }
  // Once bonds have broken, the tension of intact fibres is what holds cracked plies together
  // (no material stiffness across a crack, a string's F/l): without the geometric term of tensile
  // bonds CG needs hundreds of iterations (docs/solvers.md).
  bool damaged = false;
  for (std::size_t b = 0; b < view.row_begin[n] && !damaged; ++b)
    damaged = view.state[b] != bonds::kIntact;
  // Every process assembles the same kind of matrix (its rows of the whole one).
  if (collective) damaged = collective->sum(damaged ? 1 : 0) > 0;
  if (damaged) {
    auto& shell_sums = equilibrium.shell_sums();
    forces::compute_shell_sums(view, u.data(), shell_sums.data());
    assemble_stiffness(view, u.data(), shell_sums.data(), constrained.data(), K,
                       GeometricTerm::tension_only);
  } else {
    assemble_stiffness(view, nullptr, nullptr, constrained.data(), K);
  }
  shift_free_diagonals(equilibrium, shift, constrained, K);
  return damaged;
}

void assemble_basis_matrix(const Equilibrium& equilibrium, const PreconditionerBasis& basis,
                           double shift, std::vector<double>& shell_sums, BlockSparseMatrix& K) {
  auto view = equilibrium.view();
  const std::size_t n = equilibrium.num_particles();
  if (basis.kind == PreconditionerBasis::damaged) {
    view.state = basis.bond_state.data();
    shell_sums.resize(forces::kShellSumStride * forces::shell_sum_count(view));
    forces::compute_shell_sums(view, basis.displacement.data(), shell_sums.data());
    assemble_stiffness(view, basis.displacement.data(), shell_sums.data(), basis.constrained.data(),
                       K, GeometricTerm::tension_only);
  } else {
    // The material stiffness of the intact lattice, whatever has broken since.
    const std::vector<std::uint8_t> intact(view.row_begin[n], bonds::kIntact);
    view.state = intact.data();
    assemble_stiffness(view, nullptr, nullptr, basis.constrained.data(), K);
  }
  shift_free_diagonals(equilibrium, shift, basis.constrained, K);
}

bool AssembledBasis::assemble(Equilibrium& equilibrium, const std::vector<double>& u, double shift,
                              BlockSparseMatrix& K) {
  if (restored_) {
    assemble_basis_matrix(equilibrium, basis_, shift, shell_sums_, K);
    return damaged_ = basis_.kind == PreconditionerBasis::damaged;
  }
  damaged_ = assemble_preconditioner_matrix(equilibrium, u, shift, basis_.constrained, K);
  basis_.kind = damaged_ ? PreconditionerBasis::damaged : PreconditionerBasis::intact;
  basis_.displacement.clear();
  basis_.bond_state.clear();
  // A distributed run's basis is not stored (RefreshPolicy::every_step): no copies.
  if (damaged_ && !equilibrium.collective()) {
    const std::size_t n = equilibrium.num_particles();
    const auto* state = equilibrium.view().state;
    basis_.displacement.assign(u.begin(), u.begin() + static_cast<std::ptrdiff_t>(3 * n));
    basis_.bond_state.assign(state, state + equilibrium.view().row_begin[n]);
  }
  return damaged_;
}

void AssembledBasis::linear_solve_done(const Equilibrium& equilibrium, int cg_iterations, int limit,
                                       std::int64_t excess_limit) {
  if (basis_.first_cg < 0)
    basis_.first_cg = cg_iterations;
  else
    basis_.excess_cg += std::max<std::int64_t>(0, cg_iterations - basis_.first_cg);
  if ((cg_iterations > limit || basis_.excess_cg > excess_limit) &&
      (damaged_ || bonds_changed(equilibrium)))
    mark_stale();
}

void AssembledBasis::built(const Equilibrium& equilibrium, bool ok) {
  // A restored basis carries the uninterrupted run's counts since its build.
  if (!restored_) {
    basis_.first_cg = -1;
    basis_.excess_cg = 0;
  }
  // A restored basis may differ from the current states (it can be of a step undone since, or of
  // bonds broken later in the cascade that built it): the states are compared, not the revision.
  revision_ =
      restored_ ? std::numeric_limits<std::uint64_t>::max() : equilibrium.bond_state_revision();
  restored_ = false;
  stale_ = !ok;
}

bool AssembledBasis::bonds_changed(const Equilibrium& equilibrium) const {
  const auto revision = equilibrium.bond_state_revision();
  if (equilibrium.collective() || revision == revision_) return revision != revision_;
  const auto& view = equilibrium.view();
  const std::size_t ends = view.row_begin[equilibrium.num_particles()];
  if (basis_.kind == PreconditionerBasis::damaged)
    return !std::equal(basis_.bond_state.begin(), basis_.bond_state.end(), view.state,
                       view.state + ends);
  return std::any_of(view.state, view.state + ends,
                     [](std::uint8_t s) { return s != bonds::kIntact; });
}

void AssembledBasis::refresh(const Equilibrium& equilibrium, RefreshPolicy policy) {
  if (policy == RefreshPolicy::every_step ? damaged_ || bonds_changed(equilibrium)
                                          : !damaged_ && bonds_changed(equilibrium))
    mark_stale();
}

void AssembledBasis::restore(PreconditionerBasis basis) {
  basis_ = std::move(basis);
  stale_ = true;
  restored_ = basis_.kind != PreconditionerBasis::none;
  damaged_ = basis_.kind == PreconditionerBasis::damaged;
  revision_ = std::numeric_limits<std::uint64_t>::max();
}

}  // namespace lpm::solver
