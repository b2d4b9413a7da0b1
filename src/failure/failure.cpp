#include "lpm/failure/failure.hpp"

#include <algorithm>
#include <cmath>

#include "lpm/core/error.hpp"
#include "lpm/core/reduce.hpp"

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

// Energy calibration (docs/theory.md §9): a crack plane normal to material axis n cuts, per 4R² of
// area, one axial bond and four diagonals: G_c·4R² = R² s_c² (k_n + 4 k_d + 4 k_d').
double energy_stretch(const material::SpringConstants& s, int normal_axis, double Gc,
                      double radius) {
  double k_sum = 0;
  switch (normal_axis) {
    case 0:
      k_sum = s.k[0] + 4 * s.k[3] + 4 * s.k[4];
      break;  // k1 + 4k7 + 4k11
    case 1:
      k_sum = s.k[1] + 4 * s.k[3] + 4 * s.k[5];
      break;  // k3 + 4k7 + 4k15
    default:
      k_sum = s.k[2] + 4 * s.k[4] + 4 * s.k[5];
      break;  // k5 + 4k11 + 4k15
  }
  (void)radius;  // the R dependence enters through the k (∝ R): s_c ∝ R^(-1/2)
  return std::sqrt(4.0 * Gc / k_sum);
}

/// Critical stretch of `family` in a ply (material frame) under criterion c.
double ply_stretch(const io::FailureCriterion& c, const PlyFailure& ply,
                   const io::MaterialSpec& mat, Family family, double radius) {
  const auto& e = mat.constants;
  using K = io::FailureCriterion::Kind;
  switch (c.kind) {
    case K::none:
      return 0.0;
    case K::strength:
      switch (family) {
        case Family::a1:
          return c.Xt / e.E1;
        case Family::a2:
          return c.Yt / e.E2;
        case Family::a3:
          return c.Zt / e.E3;
        case Family::d12:
          return c.S12 / (2 * e.G12);
        case Family::d13:
          return c.S13 / (2 * e.G13);
        case Family::d23:
          return c.S23 / (2 * e.G23);
      }
      return 0.0;
    case K::energy: {
      // Fibre bonds: a plane normal to the fibre; transverse: planes normal to 2 and 3 (mode I);
      // diagonals: the weaker of the two planes they cross, with the mode II toughness.
      const double fibre_G = c.G1c;  // (a dedicated fibre toughness would go here)
      switch (family) {
        case Family::a1:
          return energy_stretch(ply.springs, 0, fibre_G, radius);
        case Family::a2:
          return energy_stretch(ply.springs, 1, c.G1c, radius);
        case Family::a3:
          return energy_stretch(ply.springs, 2, c.G1c, radius);
        case Family::d12:
          return std::min(energy_stretch(ply.springs, 0, c.G2c, radius),
                          energy_stretch(ply.springs, 1, c.G2c, radius));
        case Family::d13:
          return std::min(energy_stretch(ply.springs, 0, c.G2c, radius),
                          energy_stretch(ply.springs, 2, c.G2c, radius));
        case Family::d23:
          return std::min(energy_stretch(ply.springs, 1, c.G2c, radius),
                          energy_stretch(ply.springs, 2, c.G2c, radius));
      }
      return 0.0;
    }
    case K::stretch:
      switch (family) {
        case Family::a1:
          return c.fibre;
        case Family::a2:
        case Family::a3:
          return c.transverse;
        default:
          return c.shear;
      }
  }
  return 0.0;
}

/// Interface bond (joins two plies): normal (±z) bonds open in mode I, inclined bonds in shear.
double interface_stretch(const io::FailureCriterion& c, const FailureInputs& in,
                         const std::vector<std::uint8_t>& particle_ply, std::size_t i,
                         std::size_t j, int d) {
  const bool normal = kDirections[d].dx == 0 && kDirections[d].dy == 0;
  const auto& pi = in.plies[particle_ply[i]];
  const auto& pj = in.plies[particle_ply[j]];
  const auto& ei = pi.material->constants;
  const auto& ej = pj.material->constants;
  using K = io::FailureCriterion::Kind;
  switch (c.kind) {
    case K::strength: {
      if (normal) return c.Zt / (0.5 * (ei.E3 + ej.E3));
      // Inclined interface bonds carry the interlaminar shear: use the mean out-of-plane shear
      // modulus.
      const double G = 0.25 * (ei.G13 + ei.G23 + ej.G13 + ej.G23);
      return c.S13 / (2 * G);
    }
    case K::energy: {
      // The interface plane is normal to z (material axis 3 in both 0° and 90° plies): average the
      // two sides.
      const double si = energy_stretch(pi.springs, 2, normal ? c.G1c : c.G2c, in.radius);
      const double sj = energy_stretch(pj.springs, 2, normal ? c.G1c : c.G2c, in.radius);
      return 0.5 * (si + sj);
    }
    case K::stretch:
      return normal ? c.transverse : c.shear;
    case K::none:
      return 0.0;
  }
  return 0.0;
}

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
    const auto& mat = *in.plies[p].material;
    if (mat.failure.kind == io::FailureCriterion::Kind::none) {
      throw InputError("materials.\"" + mat.name +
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
  const bool interface_given = in.interface.kind != io::FailureCriterion::Kind::none;
  // Per ply and direction, the ply's own value (a small table: no per-bond criterion logic).
  std::vector<double> table(in.plies.size() * bonds::kNumDirections);
  for (std::size_t p = 0; p < in.plies.size(); ++p) {
    const auto& mat = *in.plies[p].material;
    for (int d = 0; d < bonds::kNumDirections; ++d)
      table[p * bonds::kNumDirections + d] = ply_stretch(
          mat.failure, in.plies[p], mat, bonds::family_in_ply(d, in.plies[p].angle), in.radius);
  }
  const double cov = in.scatter;
  const auto n = static_cast<std::ptrdiff_t>(particle_ply.size());
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      const auto j = static_cast<std::size_t>(bonds.neighbour[b]);
      const int d = bonds.direction[b];
      double s = (interface_given && particle_ply[i] != particle_ply[j])
                     ? interface_stretch(in.interface, in, particle_ply, i, j, d)
                     : table[particle_ply[i] * bonds::kNumDirections + d];
      if (cov > 0 && s > 0) {
        // Key the draw by the bond (lower particle index + its direction), the same at both ends.
        const std::uint64_t lo = std::min(i, j);
        const int dir_lo = i < j ? d : bonds::opposite(d);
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
    const bool anchored = boundary.dof_kind[3 * i] == loading::kPrescribed ||
                          boundary.dof_kind[3 * i + 1] == loading::kPrescribed ||
                          boundary.dof_kind[3 * i + 2] == loading::kPrescribed;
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
      const double L0 = v.constants->rest_length[kDirections[d].shell];
      const double* xi = v.constants->offset[d];
      const double rx = xi[0] + u[3 * j] - u[3 * i], ry = xi[1] + u[3 * j + 1] - u[3 * i + 1],
                   rz = xi[2] + u[3 * j + 2] - u[3 * i + 2];
      const double stretch = (std::sqrt(rx * rx + ry * ry + rz * rz) - L0) / L0;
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

BreakResult BondBreaker::break_batch(bonds::BondTable& bonds, double fraction, bool cleave) {
  BreakResult r;
  r.max_ratio = last_max_;
  if (last_max_ < 1.0) return r;
  // Bonds within the fraction of the most critical one; ties (symmetric lattices) break together.
  const double threshold = std::max(1.0, fraction * last_max_ * (1.0 - 1e-12));
  const std::size_t n = bonds.row_begin.size() - 1;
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
