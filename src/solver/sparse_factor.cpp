#include "lpm/solver/sparse_factor.hpp"

#include <omp.h>

#include <chrono>
#include <cstring>

#include "lpm/core/error.hpp"

#ifdef LPM_HAVE_CHOLMOD
#include <cholmod.h>
#endif

namespace lpm::solver {

#ifdef LPM_HAVE_CHOLMOD

namespace {
// CHOLMOD's supernodal kernels call BLAS; an OpenMP BLAS (Debian's libopenblas0-openmp) splits
// them over omp_get_max_threads() threads, and a split that depends on the thread count can change
// the rounding. One thread inside the factor keeps it bitwise independent of --threads (and was
// measured faster on this 2-core machine: many small supernodes; docs/solvers.md).
class SingleThreadBlas {
 public:
  SingleThreadBlas() : threads_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~SingleThreadBlas() { omp_set_num_threads(threads_); }
  SingleThreadBlas(const SingleThreadBlas&) = delete;
  SingleThreadBlas& operator=(const SingleThreadBlas&) = delete;

 private:
  int threads_;
};
}  // namespace

bool sparse_factor_available() {
  return true;
}

struct SparseCholesky::Impl {
  cholmod_common common;
  cholmod_sparse* A = nullptr;  // upper triangle, compressed columns
  cholmod_factor* L = nullptr;
  cholmod_dense *b = nullptr, *x = nullptr, *y = nullptr, *e = nullptr;  // solve2 workspace
  std::vector<std::size_t> source;  // A->x[k] = K.value[source[k]]

  Impl() {
    cholmod_l_start(&common);
    common.print = 0;
    common.supernodal = CHOLMOD_SUPERNODAL;
    // Default orderings (AMD, and METIS when it does better); the choice depends on the pattern
    // only, so it is the same for every run of a scene.
  }
  ~Impl() {
    if (L) cholmod_l_free_factor(&L, &common);
    if (A) cholmod_l_free_sparse(&A, &common);
    for (auto** d : {&b, &x, &y, &e})
      if (*d) cholmod_l_free_dense(d, &common);
    cholmod_l_finish(&common);
  }
};

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;

FactorEstimate SparseCholesky::analyze(const BlockSparseMatrix& K) {
  auto& im = *impl_;
  auto& c = im.common;
  if (im.L) cholmod_l_free_factor(&im.L, &c);
  if (im.A) cholmod_l_free_sparse(&im.A, &c);
  factorized_ = false;
  const std::size_t n = K.num_particles, dofs = 3 * n;
  // Upper triangle in compressed columns: column 3i+r holds entries (3c+q, 3i+r) with 3c+q ≤ 3i+r,
  // which by symmetry are row 3i+r of K's block row i.
  std::size_t nnz = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t blk = K.row_begin[i]; blk < K.row_begin[i + 1]; ++blk) {
      const auto col = static_cast<std::size_t>(K.column[blk]);
      if (col < i) nnz += 9;
      if (col == i) nnz += 6;
    }
  im.A = cholmod_l_allocate_sparse(dofs, dofs, nnz, 1, 1, 1, CHOLMOD_REAL, &c);
  if (!im.A) throw RunError("sparse factor: cannot allocate the matrix (out of memory)");
  auto* Ap = static_cast<SuiteSparse_long*>(im.A->p);
  auto* Ai = static_cast<SuiteSparse_long*>(im.A->i);
  im.source.resize(nnz);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r) {
      Ap[3 * i + r] = static_cast<SuiteSparse_long>(k);
      for (std::uint32_t blk = K.row_begin[i]; blk < K.row_begin[i + 1]; ++blk) {
        const auto col = static_cast<std::size_t>(K.column[blk]);
        if (col > i) break;
        for (int q = 0; q < 3; ++q) {
          if (3 * col + q > 3 * i + r) break;
          Ai[k] = static_cast<SuiteSparse_long>(3 * col + q);
          im.source[k] = 9 * static_cast<std::size_t>(blk) + 3 * r + q;
          ++k;
        }
      }
    }
  Ap[dofs] = static_cast<SuiteSparse_long>(k);
  im.L = cholmod_l_analyze(im.A, &c);
  if (!im.L) throw RunError("sparse factor: the symbolic analysis failed (out of memory?)");
  FactorEstimate est;
  est.dofs = dofs;
  est.matrix_nonzeros = static_cast<double>(nnz);
  est.flops = c.fl;
  if (im.L->is_super) {
    est.factor_nonzeros = static_cast<double>(im.L->xsize);
    est.factor_bytes = 8.0 * static_cast<double>(im.L->xsize + im.L->ssize);
  } else {
    est.factor_nonzeros = c.lnz;
    est.factor_bytes = 16.0 * c.lnz;
  }
  est.factor_bytes += 16.0 * static_cast<double>(nnz);
  static const char* names[] = {"user", "AMD", "METIS", "NESDIS", "natural", "NESDIS", "COLAMD"};
  const int ordering = im.L->ordering;
  est.ordering = (ordering >= 0 && ordering < 7) ? names[ordering] : "unknown";
  estimate_ = est;
  return est;
}

bool SparseCholesky::factorize(const BlockSparseMatrix& K) {
  auto& im = *impl_;
  if (!im.L) throw RunError("sparse factor: factorize() before analyze()");
  const auto start = std::chrono::steady_clock::now();
  auto* Ax = static_cast<double*>(im.A->x);
  const auto nnz = static_cast<std::ptrdiff_t>(im.source.size());
#pragma omp parallel for schedule(static) if (nnz > 1 << 20)
  for (std::ptrdiff_t k = 0; k < nnz; ++k) Ax[k] = K.value[im.source[k]];
  int ok = 0;
  {
    SingleThreadBlas one;
    ok = cholmod_l_factorize(im.A, im.L, &im.common);
  }
  factorized_ = ok && im.common.status == CHOLMOD_OK;
  last_factor_seconds_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++factorizations_;
  if (!factorized_ && im.common.status != CHOLMOD_NOT_POSDEF)
    throw RunError("sparse factor: numeric factorisation failed (CHOLMOD status " +
                   std::to_string(im.common.status) + ", out of memory?)");
  return factorized_;
}

void SparseCholesky::solve(const double* rhs, double* out) {
  auto& im = *impl_;
  if (!factorized_) throw RunError("sparse factor: solve() without a factor");
  auto& c = im.common;
  const std::size_t dofs = estimate_.dofs;
  if (!im.b) im.b = cholmod_l_allocate_dense(dofs, 1, dofs, CHOLMOD_REAL, &c);
  std::memcpy(im.b->x, rhs, dofs * sizeof(double));
  // solve2 reuses x, y, e across calls (no allocation after the first).
  SingleThreadBlas one;
  if (!cholmod_l_solve2(CHOLMOD_A, im.L, im.b, nullptr, &im.x, nullptr, &im.y, &im.e, &c))
    throw RunError("sparse factor: solve failed (CHOLMOD status " + std::to_string(c.status) + ")");
  std::memcpy(out, im.x->x, dofs * sizeof(double));
}

#else  // no CHOLMOD

bool sparse_factor_available() {
  return false;
}
struct SparseCholesky::Impl {};
SparseCholesky::SparseCholesky() = default;
SparseCholesky::~SparseCholesky() = default;
FactorEstimate SparseCholesky::analyze(const BlockSparseMatrix&) {
  throw RunError(
      "this build has no sparse direct solver (configure with -DLPM_WITH_CHOLMOD=ON and install "
      "libsuitesparse-dev)");
}
bool SparseCholesky::factorize(const BlockSparseMatrix&) {
  return false;
}
void SparseCholesky::solve(const double*, double*) {
  throw RunError("sparse factor: solve() without a factor");
}

#endif

}  // namespace lpm::solver
