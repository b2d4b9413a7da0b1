#pragma once
// The preconditioner of the Newton methods' CG (solver/newton.hpp) as a small strategy: the
// Gerschgorin diagonal (newton_pcg, here), a sparse Cholesky factor of the assembled stiffness
// (newton_factor, solver/factor_preconditioner.hpp) or a BoomerAMG V-cycle of it (newton_amg,
// solver/amg_preconditioner.hpp). The only difference of the methods.
#include <cstdint>
#include <limits>
#include <vector>

#include "lpm/solver/equilibrium.hpp"
#include "lpm/solver/preconditioner_basis.hpp"
#include "lpm/solver/settings.hpp"
#include "lpm/solver/sparse_factor.hpp"

namespace lpm::solver {

class Preconditioner {
 public:
  virtual ~Preconditioner() = default;
  /// Before a Newton step: make it usable at state `u` (a factor is computed if it is stale, with
  /// `stats.factorizations` counted and notes to `note`). False if it cannot be used; Newton then
  /// gives up and ADR finishes.
  virtual bool prepare(Equilibrium& equilibrium, const std::vector<double>& u,
                       const RelaxationSettings& settings, RelaxationStats& stats,
                       const MessageSink& note) = 0;
  /// z = P⁻¹ r on free DOFs (r is zero elsewhere, and so is z).
  virtual void apply(const Equilibrium& equilibrium, const std::vector<double>& r,
                     std::vector<double>& z) = 0;
  /// After the CG of a Newton step that took `cg_iterations`.
  virtual void linear_solve_done(const Equilibrium& /*equilibrium*/, int /*cg_iterations*/,
                                 const RelaxationSettings& /*settings*/) {}
  /// At the start of a load step (Solver::refresh_preconditioner).
  virtual void refresh(const Equilibrium& /*equilibrium*/, RefreshPolicy /*policy*/) {}
  /// What the preconditioner in use was built from (PreconditionerBasis::none if there is none or
  /// it is stale, and always for the diagonal).
  virtual PreconditionerBasis basis() const { return {}; }
  /// A restarted run: the next build assembles the matrix of `basis` instead of the current
  /// state's, as the uninterrupted run's preconditioner was (`none`: built from the state then).
  virtual void restore_basis(PreconditionerBasis /*basis*/) {}
  virtual const SparseCholesky* factor() const { return nullptr; }
};

/// newton_pcg: the Gerschgorin masses as a Jacobi-like diagonal; nothing to prepare.
class DiagonalPreconditioner final : public Preconditioner {
 public:
  bool prepare(Equilibrium&, const std::vector<double>&, const RelaxationSettings&,
               RelaxationStats&, const MessageSink&) override {
    return true;
  }
  void apply(const Equilibrium& equilibrium, const std::vector<double>& r,
             std::vector<double>& z) override;
};

/// The basis of the assembled preconditioners (factor, AMG) and when it is rebuilt, shared by both:
/// which state the matrix is assembled from, whether it is stale, and the restored basis of a
/// restarted run. The matrix is a function of the basis alone (with the model and the settings),
/// and so is the factor or hierarchy built from it: a restarted run that assembles from the
/// checkpoint's basis repeats the uninterrupted run's arithmetic.
class AssembledBasis {
 public:
  /// Whether the next Newton step must build the preconditioner.
  bool stale() const { return stale_; }
  /// Before a build: the matrix into `K` (assemble_preconditioner_matrix), from the restored basis
  /// when one waits, else from the current state at `u`, which becomes the basis. Returns whether
  /// the basis has broken bonds.
  bool assemble(Equilibrium& equilibrium, const std::vector<double>& u, double shift,
                BlockSparseMatrix& K);
  /// After a build: usable (`ok`) or stale again.
  void built(const Equilibrium& equilibrium, bool ok);
  void mark_stale() {
    stale_ = true;
    restored_ = false;
  }
  /// Some bond state differs from the basis's (a single process compares the states; a
  /// distributed run, whose basis is not stored, whether bonds changed since the build at all).
  bool bonds_changed(const Equilibrium& equilibrium) const;
  /// The basis has broken bonds (its matrix is the tangent at its displacement).
  bool damaged() const { return damaged_; }
  /// After a CG solve with it: stale if the solve needed more than `limit` iterations, or if the
  /// solves since the build needed more than `excess_limit` iterations in all beyond the first
  /// solve's count (each solve's excess summed), with a preconditioner of an earlier state. The
  /// second rule is what refreshes a preconditioner kept across steps that slowly goes out of
  /// date (more cracks, a larger load): a rebuild costs as much as some hundreds of CG iterations.
  /// Iteration counts, not seconds, so the decisions repeat in a restarted run.
  void linear_solve_done(const Equilibrium& equilibrium, int cg_iterations, int limit,
                         std::int64_t excess_limit);
  void refresh(const Equilibrium& equilibrium, RefreshPolicy policy);
  PreconditionerBasis basis() const {
    return stale_ && !restored_ ? PreconditionerBasis{} : basis_;
  }
  void restore(PreconditionerBasis basis);

 private:
  PreconditionerBasis basis_;
  bool stale_ = true;
  bool restored_ = false;  // basis_ is a checkpoint's, to be assembled at the next build
  bool damaged_ = false;
  // Equilibrium::bond_state_revision at the last build (none yet, or restored: no revision
  // matches, so the states are compared).
  std::uint64_t revision_ = std::numeric_limits<std::uint64_t>::max();
  std::vector<double> shell_sums_;  // of the basis displacement (not the equilibrium's own)
};

/// The matrix the assembled preconditioners (factor, AMG) stand for, at the current bond states,
/// into `K` (its pattern from stiffness_pattern): while the lattice is intact, the material
/// stiffness at the reference geometry (it depends on nothing that changes, so one matrix serves
/// every elastic step); once bonds have broken, the tangent at `u` with the geometric term of
/// tensile bonds only (the shell sums of `u` are recomputed into the equilibrium's). Constrained
/// DOFs (prescribed or frozen: !Equilibrium::is_free) get identity rows, written to
/// `constrained` (3 per stored particle: a distributed run's ghosts too, from their owners); free
/// diagonals get `shift` × the largest spring constant. Deterministic for any thread count
/// (stiffness.hpp). Returns whether some bond is broken (anywhere, in a distributed run: every
/// process assembles its owned rows of the same matrix).
bool assemble_preconditioner_matrix(Equilibrium& equilibrium, const std::vector<double>& u,
                                    double shift, std::vector<std::uint8_t>& constrained,
                                    BlockSparseMatrix& K);

/// The same matrix from the parts of a stored basis (a single process): `state` replaces the
/// view's bond states, `constrained` the equilibrium's, `u` (damaged) the displacement;
/// `shell_sums` is scratch.
void assemble_basis_matrix(const Equilibrium& equilibrium, const PreconditionerBasis& basis,
                           double shift, std::vector<double>& shell_sums, BlockSparseMatrix& K);

}  // namespace lpm::solver
