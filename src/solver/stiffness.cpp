#include "lpm/solver/stiffness.hpp"

#include <algorithm>
#include <cmath>

#include "lpm/core/reduce.hpp"
#include "lpm/forces/bond_law.hpp"

namespace lpm::solver {

using bonds::kDirections;
using bonds::kIntact;
using bonds::kNumDirections;

void BlockSparseMatrix::multiply(const double* x, double* y) const {
  const auto n = static_cast<std::ptrdiff_t>(num_particles);
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    double acc[3] = {0, 0, 0};
    for (std::uint32_t blk = row_begin[i]; blk < row_begin[i + 1]; ++blk) {
      const double* a = &value[9 * static_cast<std::size_t>(blk)];
      const double* xc = &x[3 * static_cast<std::size_t>(column[blk])];
      for (int r = 0; r < 3; ++r)
        acc[r] += a[3 * r] * xc[0] + a[3 * r + 1] * xc[1] + a[3 * r + 2] * xc[2];
    }
    for (int r = 0; r < 3; ++r) y[3 * i + r] = acc[r];
  }
}

std::int64_t BlockSparseMatrix::find(std::size_t row, std::int32_t col) const {
  const auto first = column.begin() + row_begin[row];
  const auto last = column.begin() + row_begin[row + 1];
  const auto it = std::lower_bound(first, last, col);
  return (it != last && *it == col) ? it - column.begin() : -1;
}

BlockSparseMatrix stiffness_pattern(const forces::LatticeView& v, Stencil stencil) {
  BlockSparseMatrix K;
  K.stencil = stencil;
  K.num_particles = v.num_particles;
  const auto n = static_cast<std::ptrdiff_t>(v.num_particles);
  // Two sweeps: count the distinct columns of each row, then fill (rows are independent).
  std::vector<std::vector<std::int32_t>> rows(v.num_particles);
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    auto& cols = rows[i];
    cols.push_back(static_cast<std::int32_t>(i));
    for (std::uint32_t b = v.row_begin[i]; b < v.row_begin[i + 1]; ++b) {
      const auto j = v.neighbour[b];
      cols.push_back(j);
      if (stencil == Stencil::local) continue;
      // Mirror rule: the far ends of the bonds of j that share ghosts with b's mate end (a
      // Cauchy material has no nonlocal couplings to bring them in).
      if (v.ghosts)
        forces::for_each_cross(*v.ghosts, v.ghosts->mate_slot[b],
                               [&](std::uint32_t m, double) { cols.push_back(v.neighbour[m]); });
      if (!v.constants->nonlocal) continue;
      // Nonlocal couplings: the far ends of j's bonds of the same shell (j's shell energy).
      const int s = kDirections[v.direction[b]].shell;
      const auto jj = static_cast<std::size_t>(j);
      for (std::uint32_t m = v.row_begin[jj]; m < v.row_begin[jj + 1]; ++m)
        if (kDirections[v.direction[m]].shell == s) cols.push_back(v.neighbour[m]);
    }
    std::sort(cols.begin(), cols.end());
    cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
    cols.shrink_to_fit();
  }
  K.row_begin.assign(v.num_particles + 1, 0);
  for (std::size_t i = 0; i < v.num_particles; ++i)
    K.row_begin[i + 1] = K.row_begin[i] + static_cast<std::uint32_t>(rows[i].size());
  K.column.resize(K.row_begin.back());
  for (std::size_t i = 0; i < v.num_particles; ++i) {
    std::copy(rows[i].begin(), rows[i].end(), K.column.begin() + K.row_begin[i]);
    std::vector<std::int32_t>().swap(rows[i]);
  }
  K.value.assign(9 * K.column.size(), 0.0);
  return K;
}

namespace {

// Unit vector of bond end b at particle i: current (displacement given) or reference geometry.
inline void unit_vector(const forces::LatticeView& v, std::size_t i, std::uint32_t b,
                        const double* u, double* unit) {
  const int d = v.direction[b];
  const double* xi = v.constants->offset[d];
  if (!u) {
    const double len = v.constants->rest_length[kDirections[d].shell];
    for (int a = 0; a < 3; ++a) unit[a] = xi[a] / len;
    return;
  }
  const auto j = static_cast<std::size_t>(v.neighbour[b]);
  forces::bond_elongation(xi, u[3 * j] - u[3 * i], u[3 * j + 1] - u[3 * i + 1],
                          u[3 * j + 2] - u[3 * i + 2],
                          v.constants->rest_length[kDirections[d].shell], unit);
}

// block += coef · a bᵀ
inline void add_outer(double* block, double coef, const double* a, const double* b) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) block[3 * r + c] += coef * a[r] * b[c];
}

}  // namespace

void assemble_stiffness(const forces::LatticeView& v, const double* u, const double* sums,
                        const std::uint8_t* constrained, BlockSparseMatrix& K,
                        GeometricTerm geometric) {
  const auto n = static_cast<std::ptrdiff_t>(v.num_particles);
  const auto& c = *v.constants;
  const bool nonlocal = K.stencil == Stencil::tangent && c.nonlocal;
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const std::uint32_t lo = K.row_begin[i], hi = K.row_begin[i + 1];
    std::fill(K.value.begin() + 9 * static_cast<std::ptrdiff_t>(lo),
              K.value.begin() + 9 * static_cast<std::ptrdiff_t>(hi), 0.0);
    auto block = [&](std::int32_t col) {
      return &K.value[9 * static_cast<std::size_t>(K.find(i, col))];
    };
    double* Kii = block(static_cast<std::int32_t>(i));
    for (std::uint32_t b = v.row_begin[i]; b < v.row_begin[i + 1]; ++b) {
      if (v.state[b] != kIntact) continue;
      const int d = v.direction[b];
      const int s = kDirections[d].shell;
      const auto j = v.neighbour[b];
      const auto jj = static_cast<std::size_t>(j);
      double* Kij = block(j);
      double eb[3];
      unit_vector(v, i, b, u, eb);
      const double wb = forces::sum_weight(v, b), wbj = forces::mate_sum_weight(v, b);
      // Local springs of both ends' energies: ¼(w_b kⁱ + w_b' kʲ) along e_b.
      const double k_local =
          forces::bond_constant(forces::local_weight(v, b), forces::mate_local_weight(v, b),
                                c.k_at(v.ply[i], d), c.k_at(v.ply[jj], d));
      add_outer(Kii, k_local, eb, eb);
      add_outer(Kij, -k_local, eb, eb);
      if (u) {
        // Geometric stiffness (F / l)(I − e eᵀ): the bond's tension rotating with it.
        double elongation = 0;
        const double F = forces::bond_end_tension(v, i, b, u, sums, &elongation);
        const double geo = (geometric == GeometricTerm::tension_only && F < 0)
                               ? 0.0
                               : F / (elongation + c.rest_length[s]);
        for (int r = 0; r < 3; ++r)
          for (int q = 0; q < 3; ++q) {
            const double g = geo * ((r == q ? 1.0 : 0.0) - eb[r] * eb[q]);
            Kii[3 * r + q] += g;
            Kij[3 * r + q] -= g;
          }
      }
      if (v.ghosts && K.stencil == Stencil::tangent) {
        // Mirror rule: ¼ k x between b and each bond end m sharing ghosts with it at either end
        // (forces.hpp), on the same blocks as the nonlocal couplings below.
        auto cross_couplings = [&](std::size_t owner, std::uint32_t slot, double* near) {
          const double k_end = c.k_at(v.ply[owner], d);
          forces::for_each_cross(*v.ghosts, slot, [&](std::uint32_t m, double x) {
            if (v.state[m] != kIntact) return;
            double em[3];
            unit_vector(v, owner, m, u, em);
            add_outer(near, 0.25 * k_end * x, eb, em);
            add_outer(block(v.neighbour[m]), -0.25 * k_end * x, eb, em);
          });
        };
        cross_couplings(i, v.ghosts->slot[b], Kii);
        cross_couplings(jj, v.ghosts->mate_slot[b], Kij);
      }
      if (!nonlocal) continue;
      // Nonlocal couplings of bond b through the shell energy of one of its ends (`owner`, i or
      // j, where b's end has weight w_end): ⅛ w_end w_m (T_b + T_m) e_b e_mᵀ for every bond m of
      // that shell, on the block of b's other end in this row (`near`: (i,i) for owner i, (i,j)
      // for owner j, since g_b at i is −e_b) and, negated, on the block of m's far end.
      auto shell_couplings = [&](std::size_t owner, double w_end, double* near) {
        const double* T = &c.T[static_cast<std::size_t>(v.ply[owner]) * kNumDirections];
        for (std::uint32_t m = v.row_begin[owner]; m < v.row_begin[owner + 1]; ++m) {
          const int dm = v.direction[m];
          if (v.state[m] != kIntact || kDirections[dm].shell != s) continue;
          double em[3];
          unit_vector(v, owner, m, u, em);
          const double coef = forces::shell_coupling(w_end, forces::sum_weight(v, m), T[d], T[dm]);
          add_outer(near, coef, eb, em);
          add_outer(block(v.neighbour[m]), -coef, eb, em);
        }
      };
      shell_couplings(i, wb, Kii);
      shell_couplings(jj, wbj, Kij);
    }
    if (!constrained) continue;
    // Identity rows and columns for constrained DOFs.
    for (std::uint32_t blk = lo; blk < hi; ++blk) {
      double* a = &K.value[9 * static_cast<std::size_t>(blk)];
      const auto col = static_cast<std::size_t>(K.column[blk]);
      for (int r = 0; r < 3; ++r)
        for (int q = 0; q < 3; ++q)
          if (constrained[3 * i + r] || constrained[3 * col + q]) a[3 * r + q] = 0.0;
      if (col == i)
        for (int r = 0; r < 3; ++r)
          if (constrained[3 * i + r]) a[4 * r] = 1.0;
    }
  }
}

}  // namespace lpm::solver
