#include "lpm/failure/failure.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include <Eigen/Dense>

#include "lpm/core/error.hpp"
#include "lpm/core/reduce.hpp"
#include "lpm/forces/bond_law.hpp"

namespace lpm::failure {

using bonds::kDirections;
using material::Family;

const char* damage_group_name(DamageGroup g) {
  static constexpr const char* names[] = {"fibre", "matrix", "shear", "interface"};
  return names[static_cast<int>(g)];
}

DamageGroup damage_group(const bonds::BondTable& bonds, const std::uint8_t* particle_ply,
                         const std::vector<double>& ply_angle, std::size_t i, std::uint32_t b) {
  const auto j = static_cast<std::size_t>(bonds.neighbour[b]);
  const int pi = particle_ply[i];
  if (pi != particle_ply[j]) return DamageGroup::interface;
  switch (bonds::family_in_ply(bonds.direction[b], ply_angle[static_cast<std::size_t>(pi)])) {
    case Family::a1:
      return DamageGroup::fibre;
    case Family::a2:
    case Family::a3:
      return DamageGroup::matrix;
    default:
      return DamageGroup::shear;
  }
}

namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// Standard normal from two hashed uniforms (Box–Muller), a pure function of (seed, key).
double hashed_normal(std::uint64_t seed, std::uint64_t key) {
  const std::uint64_t a = splitmix64(seed ^ splitmix64(2 * key));
  const std::uint64_t b = splitmix64(seed ^ splitmix64(2 * key + 1));
  const double u1 = (static_cast<double>(a >> 11) + 0.5) / 9007199254740992.0;
  const double u2 = static_cast<double>(b >> 11) / 9007199254740992.0;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace

void check_failure_data(const FailureInputs& in) {
  for (std::size_t p = 0; p < in.plies.size(); ++p) {
    const auto& ply = in.plies[p];
    if (!ply.criterion) {
      throw InputError("materials.\"" + ply.material_name +
                       "\".failure: failure is enabled but this material (laminate.plies[" +
                       std::to_string(p) +
                       "]) has no failure criterion; give one or set failure.enabled to false");
    }
  }
}

std::vector<double> critical_stretches(const bonds::BondTable& bonds,
                                       const std::vector<std::uint8_t>& particle_ply,
                                       const std::vector<std::uint8_t>& no_fail,
                                       const FailureInputs& in) {
  std::vector<double> crit(bonds.num_bond_ends(), 0.0);
  const bool interface_given = in.interface.has_value();
  // Per ply and direction, the ply's own value (a small table: no per-bond criterion logic).
  std::vector<double> table(in.plies.size() * bonds::kNumDirections);
  for (std::size_t p = 0; p < in.plies.size(); ++p) {
    const auto& ply = in.plies[p];
    for (int d = 0; d < bonds::kNumDirections; ++d)
      table[p * bonds::kNumDirections + d] =
          ply.criterion ? ply_stretch(*ply.criterion, ply.properties,
                                      bonds::family_in_ply(d, ply.angle), in.radius)
                        : 0.0;  // a ply without a criterion never breaks
  }
  const double cov = in.scatter;
  const auto n = static_cast<std::ptrdiff_t>(particle_ply.size());
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      const auto j = static_cast<std::size_t>(bonds.neighbour[b]);
      const int d = bonds.direction[b];
      // Interface bonds: normal (±z) ones open in mode I, inclined ones in shear.
      double s =
          (interface_given && particle_ply[i] != particle_ply[j])
              ? interface_stretch(*in.interface, in.plies[particle_ply[i]].properties,
                                  in.plies[particle_ply[j]].properties,
                                  kDirections[d].dx == 0 && kDirections[d].dy == 0, in.radius)
              : table[particle_ply[i] * bonds::kNumDirections + d];
      if (cov > 0 && s > 0) {
        // Key the draw by the bond (lower particle index + its direction), the same at both ends.
        const std::uint64_t gi =
            in.global_index ? static_cast<std::uint64_t>(in.global_index[i]) : i;
        const std::uint64_t gj =
            in.global_index ? static_cast<std::uint64_t>(in.global_index[j]) : j;
        const std::uint64_t lo = std::min(gi, gj);
        const int dir_lo = gi < gj ? d : bonds::opposite(d);
        const double factor =
            std::clamp(1.0 + cov * hashed_normal(in.seed, lo * 18 + dir_lo), 0.2, 1.8);
        s *= factor;
      }
      // A zero critical stretch never breaks: grips and tabs (failure.no_fail) hold.
      if (!no_fail.empty() && (no_fail[i] || no_fail[j])) s = 0;
      crit[b] = s;
    }
  }
  return crit;
}

std::vector<std::uint8_t> detached_particles(const bonds::BondTable& bonds,
                                             const loading::Boundary& boundary, std::size_t n) {
  std::vector<std::uint8_t> detached(n, 1);
  std::vector<std::size_t> stack;
  for (std::size_t i = 0; i < n; ++i) {
    const bool anchored = loading::has_prescribed_dof(boundary, i);
    if (anchored && detached[i]) {
      detached[i] = 0;
      stack.push_back(i);
    }
  }
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      const auto j = static_cast<std::size_t>(bonds.neighbour[b]);
      if (bonds.state[b] == bonds::kIntact && detached[j]) {
        detached[j] = 0;
        stack.push_back(j);
      }
    }
  }
  return detached;
}

bool is_mechanism(const bonds::BondTable& bonds, std::size_t i) {
  // M = Σ d dᵀ over the intact bonds' integer lattice offsets: positive semi-definite, singular
  // exactly when the offsets do not span 3-D. Integer arithmetic makes the test exact.
  std::int64_t m[3][3] = {};
  int intact = 0;
  for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
    if (bonds.state[b] != bonds::kIntact) continue;
    ++intact;
    const auto& dir = kDirections[bonds.direction[b]];
    const std::int64_t d[3] = {dir.dx, dir.dy, dir.dz};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m[r][c] += d[r] * d[c];
  }
  if (intact == 0) return false;
  const std::int64_t det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  return det == 0;
}

std::vector<std::size_t> planar_particles(const bonds::BondTable& bonds,
                                          const loading::Boundary& boundary, std::size_t count) {
  std::vector<std::size_t> found;
  for (std::size_t i = 0; i < count; ++i)
    if (!loading::has_prescribed_dof(boundary, i) && is_mechanism(bonds, i)) found.push_back(i);
  return found;
}

std::int64_t remove_mechanisms(bonds::BondTable& bonds, const loading::Boundary& boundary) {
  const std::size_t n = bonds.row_begin.size() - 1;
  std::int64_t broken = 0;
  for (;;) {
    const auto found = planar_particles(bonds, boundary, n);
    if (found.empty()) return broken;
    broken += break_all_bonds(bonds, found);
  }
}

namespace {
int intact_bond_count(const bonds::BondTable& bonds, std::size_t i) {
  int count = 0;
  for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
    count += bonds.state[b] == bonds::kIntact;
  return count;
}
}  // namespace

std::size_t cluster_mechanism(const bonds::BondTable& bonds, const loading::Boundary& boundary,
                              std::size_t seed, std::vector<std::size_t>& members) {
  auto weak = [&](std::size_t i) {
    const int count = intact_bond_count(bonds, i);
    return count > 0 && count <= kClusterWeakBonds && !loading::has_prescribed_dof(boundary, i);
  };
  if (!weak(seed)) return 0;
  std::vector<std::size_t> window{seed};
  for (std::uint32_t b = bonds.row_begin[seed]; b < bonds.row_begin[seed + 1]; ++b) {
    const auto j = static_cast<std::size_t>(bonds.neighbour[b]);
    if (bonds.state[b] == bonds::kIntact && weak(j)) window.push_back(j);
  }
  auto slot = [&](std::size_t j) {
    const auto it = std::find(window.begin(), window.end(), j);
    return it == window.end() ? -1 : static_cast<int>(it - window.begin());
  };
  // Compatibility matrix: one row per intact bond touching the window, d · (u_j − u_i) with the
  // bond's integer lattice offset d (a row's scale does not change the rank), outside DOFs fixed.
  // Its entries are small integers, so the fully pivoted LU decides the rank without ambiguity.
  std::vector<std::array<int, 5>> rows;  // column of i, column of j (-1: fixed), d
  for (std::size_t k = 0; k < window.size(); ++k)
    for (std::uint32_t b = bonds.row_begin[window[k]]; b < bonds.row_begin[window[k] + 1]; ++b) {
      if (bonds.state[b] != bonds::kIntact) continue;
      const int other = slot(static_cast<std::size_t>(bonds.neighbour[b]));
      if (other >= 0 && other < static_cast<int>(k)) continue;  // counted from the other end
      const auto& dir = kDirections[bonds.direction[b]];
      rows.push_back({static_cast<int>(k), other, dir.dx, dir.dy, dir.dz});
    }
  const auto cols = static_cast<Eigen::Index>(3 * window.size());
  Eigen::MatrixXd compat = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), cols);
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (int a = 0; a < 3; ++a) {
      const auto row = static_cast<Eigen::Index>(r);
      compat(row, 3 * rows[r][0] + a) = -rows[r][2 + a];
      if (rows[r][1] >= 0) compat(row, 3 * rows[r][1] + a) = rows[r][2 + a];
    }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(compat);
  if (lu.rank() == cols) return 0;
  const Eigen::MatrixXd kernel = lu.kernel();
  const double scale = kernel.cwiseAbs().maxCoeff();
  std::size_t added = 0;
  for (std::size_t k = 0; k < window.size(); ++k) {
    if (kernel.middleRows(3 * static_cast<Eigen::Index>(k), 3).cwiseAbs().maxCoeff() <=
        1e-9 * scale)
      continue;  // does not move in any zero-energy motion
    const auto it = std::lower_bound(members.begin(), members.end(), window[k]);
    if (it != members.end() && *it == window[k]) continue;
    members.insert(it, window[k]);
    ++added;
  }
  return added;
}

std::vector<std::size_t> cluster_mechanisms(const bonds::BondTable& bonds,
                                            const loading::Boundary& boundary,
                                            const std::vector<std::size_t>& seeds) {
  std::vector<std::size_t> found;
  for (const std::size_t s : seeds)
    if (!std::binary_search(found.begin(), found.end(), s))
      cluster_mechanism(bonds, boundary, s, found);
  return found;
}

std::int64_t break_all_bonds(bonds::BondTable& bonds, const std::vector<std::size_t>& particles) {
  std::int64_t broken = 0;
  for (const std::size_t i : particles)
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      if (bonds.state[b] != bonds::kIntact) continue;
      bonds.state[b] = bonds::kBroken;
      bonds.state[bonds.mate(b)] = bonds::kBroken;
      ++broken;
    }
  return broken;
}

std::vector<std::size_t> changed_particles(const bonds::BondTable& bonds,
                                           const std::vector<std::uint8_t>& state_before,
                                           std::size_t count) {
  std::vector<std::size_t> changed;
  for (std::size_t i = 0; i < count; ++i)
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
      if (bonds.state[b] != state_before[b]) {
        changed.push_back(i);
        break;
      }
  return changed;
}

std::int64_t remove_mechanisms(bonds::BondTable& bonds, const loading::Boundary& boundary,
                               const std::vector<std::uint8_t>& state_before) {
  const std::size_t n = bonds.row_begin.size() - 1;
  std::int64_t broken = 0;
  std::vector<std::size_t> seeds = changed_particles(bonds, state_before, n);
  std::vector<std::uint8_t> snapshot;
  for (;;) {
    snapshot = bonds.state;
    broken += remove_mechanisms(bonds, boundary);
    const auto planar = changed_particles(bonds, snapshot, n);
    std::vector<std::size_t> merged;
    std::set_union(seeds.begin(), seeds.end(), planar.begin(), planar.end(),
                   std::back_inserter(merged));
    const auto found = cluster_mechanisms(bonds, boundary, merged);
    if (found.empty()) return broken;
    snapshot = bonds.state;
    broken += break_all_bonds(bonds, found);
    seeds = changed_particles(bonds, snapshot, n);
  }
}

double BondBreaker::max_ratio(const forces::LatticeView& v, const double* u,
                              const std::vector<double>& crit) {
  const auto n = static_cast<std::ptrdiff_t>(v.num_particles);
  double best = 0;
#pragma omp parallel for schedule(static) reduction(max : best) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    for (std::uint32_t b = v.row_begin[i]; b < v.row_begin[i + 1]; ++b) {
      ratio_[b] = 0;
      if (v.state[b] != bonds::kIntact) continue;
      const auto j = static_cast<std::size_t>(v.neighbour[b]);
      const int d = v.direction[b];
      const double stretch = forces::stretch(forces::bond_vector(v.constants->offset[d], u, i, j),
                                             v.constants->rest_length[kDirections[d].shell]);
      if (stretch <= 0 || crit[b] <= 0) continue;  // compression never breaks a bond
      ratio_[b] = stretch / crit[b];
      best = std::max(best, ratio_[b]);
    }
  }
  last_max_ = best;
  return best;  // max is exact, so the result does not depend on the thread count
}

namespace {
// Break the diagonals of particle i whose offset points to side `sign` of axis `axis`.
std::int64_t sever_diagonals(bonds::BondTable& bonds, std::size_t i, int axis, int sign) {
  std::int64_t broken = 0;
  for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
    const auto& dir = kDirections[bonds.direction[b]];
    const int component = axis == 0 ? dir.dx : (axis == 1 ? dir.dy : dir.dz);
    if (dir.shell != 1 || component != sign || bonds.state[b] != bonds::kIntact) continue;
    bonds.state[b] = bonds::kBroken;
    bonds.state[bonds.mate(b)] = bonds::kBroken;
    ++broken;
  }
  return broken;
}
}  // namespace

BreakResult BondBreaker::break_batch(bonds::BondTable& bonds, double fraction, bool cleave,
                                     std::size_t rows) {
  BreakResult r;
  r.max_ratio = last_max_;
  if (last_max_ < 1.0) return r;
  // Bonds within the fraction of the most critical one; ties (symmetric lattices) break together.
  const double threshold = std::max(1.0, fraction * last_max_ * (1.0 - 1e-12));
  const std::size_t n = std::min(rows, bonds.row_begin.size() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      if (bonds.state[b] != bonds::kIntact) continue;
      const std::uint32_t mate = bonds.mate(b);
      // The bond fails when either end's ratio (each with its own critical stretch) reaches the
      // threshold.
      if (std::max(ratio_[b], ratio_[mate]) >= threshold) {
        bonds.state[b] = bonds::kBroken;
        bonds.state[mate] = bonds::kBroken;
        ++r.broken;
        if (cleave && kDirections[bonds.direction[b]].shell == 0) cleaved_.push_back(b);
      }
    }
  }
  for (const std::uint32_t b : cleaved_) {
    const auto& dir = kDirections[bonds.direction[b]];
    const int axis = dir.dx != 0 ? 0 : (dir.dy != 0 ? 1 : 2);
    const int sign = dir.dx + dir.dy + dir.dz;
    // Owner of b: the particle whose row holds it.
    const std::size_t i = static_cast<std::size_t>(
        std::upper_bound(bonds.row_begin.begin(), bonds.row_begin.end(), b) -
        bonds.row_begin.begin() - 1);
    r.broken += sever_diagonals(bonds, i, axis, sign);
    r.broken += sever_diagonals(bonds, static_cast<std::size_t>(bonds.neighbour[b]), axis, -sign);
  }
  cleaved_.clear();
  return r;
}

}  // namespace lpm::failure
