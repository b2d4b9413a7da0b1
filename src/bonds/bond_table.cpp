#include "lpm/bonds/bond_table.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "lpm/core/error.hpp"
#include "lpm/lattice/cell_list.hpp"

namespace lpm::bonds {

std::uint32_t BondTable::mate(std::uint32_t b) const {
  const auto j = static_cast<std::size_t>(neighbour[b]);
  const std::uint8_t back = static_cast<std::uint8_t>(opposite(direction[b]));
  for (std::uint32_t m = row_begin[j]; m < row_begin[j + 1]; ++m)
    if (direction[m] == back) return m;
  return static_cast<std::uint32_t>(-1);  // unreachable for a consistent table
}

namespace {

// Where does the open segment p→q cross the segment a→b (in the x-y plane)? Returns the
// parameter t in (0, 1) along p→q, or -1 when it does not cross. Touching at an end point of p→q
// does not count, so a notch lying on a plane of sites removes no bond to those sites.
double crossing(const double p[2], const double q[2], const std::array<double, 2>& a,
                const std::array<double, 2>& b) {
  auto cross = [](double ux, double uy, double vx, double vy) { return ux * vy - uy * vx; };
  const double rx = q[0] - p[0], ry = q[1] - p[1];
  const double sx = b[0] - a[0], sy = b[1] - a[1];
  const double denom = cross(rx, ry, sx, sy);
  if (std::abs(denom) < 1e-14 * (std::abs(rx) + std::abs(ry)) * (std::abs(sx) + std::abs(sy)))
    return -1.0;
  const double t = cross(a[0] - p[0], a[1] - p[1], sx, sy) / denom;  // along the bond
  const double u = cross(a[0] - p[0], a[1] - p[1], rx, ry) / denom;  // along the notch
  const double eps = 1e-9;
  return t > eps && t < 1.0 - eps && u >= -eps && u <= 1.0 + eps ? t : -1.0;
}

// Does the bond p→q cross the notch? Through the thickness unless the notch has a z range; then
// only where the crossing point's z lies in it (edges included, within 1e-9 of the bond length,
// so that p→q and q→p agree).
bool crosses_notch(const double p[3], const double q[3], const config::CutoutSpec& c) {
  const double t = crossing(p, q, c.from, c.to);
  if (t < 0) return false;
  if (!c.z_limited) return true;
  const double z = p[2] + t * (q[2] - p[2]);
  const double eps = 1e-9 * (std::abs(q[0] - p[0]) + std::abs(q[1] - p[1]) + std::abs(q[2] - p[2]));
  return z >= c.z_range[0] - eps && z <= c.z_range[1] + eps;
}

// Does the segment p→q cross the plane z = c.z at a point inside the delamination rectangle?
// The plane lies between particle layers, so a bond either crosses it or lies wholly on one side.
bool crosses_delamination(const double p[3], const double q[3], const config::CutoutSpec& c) {
  if ((p[2] - c.z) * (q[2] - c.z) >= 0) return false;
  const double t = (c.z - p[2]) / (q[2] - p[2]);
  const double x = p[0] + t * (q[0] - p[0]), y = p[1] + t * (q[1] - p[1]);
  const double eps = 1e-9 * (std::abs(q[0] - p[0]) + std::abs(q[1] - p[1]) + std::abs(q[2] - p[2]));
  return x >= c.from[0] - eps && x <= c.to[0] + eps && y >= c.from[1] - eps && y <= c.to[1] + eps;
}

}  // namespace

BondTable build_bonds(const lattice::Grid& grid, const lattice::ParticleStore& particles,
                      const std::vector<config::CutoutSpec>& cutouts) {
  const std::size_t n = particles.size();
  const double h = grid.spacing();
  const double cutoff = h * std::sqrt(2.0) * (1.0 + 1e-6);
  lattice::CellList cells(particles.position, n, cutoff);

  std::vector<const config::CutoutSpec*> notches, delaminations;
  for (const auto& c : cutouts) {
    if (c.kind == config::CutoutSpec::Kind::notch) notches.push_back(&c);
    if (c.kind == config::CutoutSpec::Kind::delamination) delaminations.push_back(&c);
  }

  BondTable table;
  table.row_begin.assign(n + 1, 0);
  // Two sweeps (count, then fill) so the rows are allocated exactly once.
  std::vector<std::vector<std::pair<std::uint8_t, std::int32_t>>> rows(n);
  std::vector<std::int32_t> scratch;
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &particles.position[3 * i];
    auto& row = rows[i];
    cells.for_each_neighbour(
        i,
        [&](std::size_t j, double) {
          const double* q = &particles.position[3 * j];
          const int dx = static_cast<int>(std::lround((q[0] - p[0]) / h));
          const int dy = static_cast<int>(std::lround((q[1] - p[1]) / h));
          const int dz = static_cast<int>(std::lround((q[2] - p[2]) / h));
          const int d = direction_index(dx, dy, dz);
          if (d < 0) return;
          for (const auto* notch : notches)
            if (crosses_notch(p, q, *notch)) return;
          for (const auto* delamination : delaminations)
            if (crosses_delamination(p, q, *delamination)) return;
          row.emplace_back(static_cast<std::uint8_t>(d), static_cast<std::int32_t>(j));
        },
        scratch);
    std::sort(row.begin(), row.end());
    table.row_begin[i + 1] = table.row_begin[i] + static_cast<std::uint32_t>(row.size());
  }
  const std::size_t ends = table.row_begin[n];
  if (ends > std::numeric_limits<std::uint32_t>::max() / 2)
    throw InputError("the scene has too many bonds");
  table.neighbour.resize(ends);
  table.direction.resize(ends);
  table.state.assign(ends, kIntact);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t b = table.row_begin[i];
    for (const auto& [d, j] : rows[i]) {
      table.direction[b] = d;
      table.neighbour[b] = j;
      ++b;
    }
  }
  return table;
}

void apply_surface_correction(BondTable& bonds, const lattice::Grid& grid,
                              const lattice::ParticleStore& particles,
                              const std::vector<std::uint8_t>& prescribed_axes) {
  const std::size_t n = particles.size();
  const long nx = grid.nx, ny = grid.ny, nz = grid.nz;
  // Which sites hold a particle (holes remove some).
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(nx * ny * nz), 0);
  auto site_index = [&](long x, long y, long z) {
    return static_cast<std::size_t>((z * ny + y) * nx + x);
  };
  for (std::size_t i = 0; i < n; ++i)
    occupied[site_index(particles.site[3 * i], particles.site[3 * i + 1],
                        particles.site[3 * i + 2])] = 1;
  bonds.weight.assign(bonds.num_bond_ends(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      const auto& dir = kDirections[bonds.direction[b]];
      const long x = particles.site[3 * i] - dir.dx, y = particles.site[3 * i + 1] - dir.dy,
                 z = particles.site[3 * i + 2] - dir.dz;
      const bool inside = x >= 0 && x < nx && y >= 0 && y < ny && z >= 0 && z < nz;
      if (inside && occupied[site_index(x, y, z)]) continue;
      const std::uint8_t axes = prescribed_axes.empty() ? 0 : prescribed_axes[i];
      const std::uint8_t bond_axes = static_cast<std::uint8_t>(
          (dir.dx != 0 ? 1 : 0) | (dir.dy != 0 ? 2 : 0) | (dir.dz != 0 ? 4 : 0));
      if (axes & bond_axes) continue;
      bonds.weight[b] |= 1;
    }
  }
  for (std::uint32_t b = 0; b < bonds.num_bond_ends(); ++b)
    if (bonds.weight[bonds.mate(b)] & 1) bonds.weight[b] |= 2;
}

namespace {

// Which lattice sites hold a particle (holes remove some), as a predicate on site indices that
// is false off the grid.
class Occupancy {
 public:
  Occupancy(const lattice::Grid& grid, const lattice::ParticleStore& particles)
      : nx_(grid.nx),
        ny_(grid.ny),
        nz_(grid.nz),
        occupied_(static_cast<std::size_t>(nx_ * ny_ * nz_), 0) {
    for (std::size_t i = 0; i < particles.size(); ++i)
      occupied_[index(particles.site[3 * i], particles.site[3 * i + 1],
                      particles.site[3 * i + 2])] = 1;
  }
  bool operator()(long x, long y, long z) const {
    return x >= 0 && x < nx_ && y >= 0 && y < ny_ && z >= 0 && z < nz_ && occupied_[index(x, y, z)];
  }

 private:
  std::size_t index(long x, long y, long z) const {
    return static_cast<std::size_t>((z * ny_ + y) * nx_ + x);
  }
  long nx_, ny_, nz_;
  std::vector<std::uint8_t> occupied_;
};

std::uint8_t axes_of(const Direction& d) {
  return static_cast<std::uint8_t>((d.dx != 0 ? 1 : 0) | (d.dy != 0 ? 2 : 0) | (d.dz != 0 ? 4 : 0));
}

}  // namespace

void apply_mirror_correction(BondTable& bonds, const lattice::Grid& grid,
                             const lattice::ParticleStore& particles,
                             const std::vector<std::uint8_t>& prescribed_axes) {
  const std::size_t n = particles.size();
  const Occupancy occupied(grid, particles);
  FaceGhosts& g = bonds.ghosts;
  g = FaceGhosts{};
  g.slot.assign(bonds.num_bond_ends(), 0);
  // Slot 0: the neutral slot of every bond end that no ghost is made from.
  g.local_weight.push_back(1.0);
  g.sum_weight.push_back(1.0);
  g.cross_begin.assign(2, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t* site = &particles.site[3 * i];
    const std::uint32_t first = bonds.row_begin[i], last = bonds.row_begin[i + 1];
    int end_of[kNumDirections];  // bond end of each direction present at i (row offset), or -1
    std::fill(std::begin(end_of), std::end(end_of), -1);
    for (std::uint32_t b = first; b < last; ++b)
      end_of[bonds.direction[b]] = static_cast<int>(b - first);
    // Ghost coefficients per row offset: Σ a, Σ a², and Σ a_b a_c for pairs.
    double sum_a[kNumDirections] = {}, sum_a2[kNumDirections] = {};
    double pair[kNumDirections][kNumDirections] = {};
    const std::uint8_t prescribed = prescribed_axes.empty() ? 0 : prescribed_axes[i];
    for (int d = 0; d < kNumDirections; ++d) {
      if (end_of[d] >= 0) continue;
      const auto& dir = kDirections[d];
      // An occupied site without a bond: cut by a notch or a delamination, a crack.
      if (occupied(site[0] + dir.dx, site[1] + dir.dy, site[2] + dir.dz)) continue;
      if (prescribed & axes_of(dir)) continue;
      const int step[3] = {dir.dx, dir.dy, dir.dz};
      int mirror[3] = {dir.dx, dir.dy, dir.dz};
      for (int a = 0; a < 3; ++a) {
        if (step[a] == 0) continue;
        const int axial[3] = {a == 0 ? step[a] : 0, a == 1 ? step[a] : 0, a == 2 ? step[a] : 0};
        if (!occupied(site[0] + axial[0], site[1] + axial[1], site[2] + axial[2]))
          mirror[a] = -step[a];
      }
      int partners[2], count = 0;
      const int twin = end_of[opposite(d)];
      if (twin >= 0) partners[count++] = twin;
      const int m = direction_index(mirror[0], mirror[1], mirror[2]);
      if (m >= 0 && m != d && m != opposite(d) && end_of[m] >= 0) partners[count++] = end_of[m];
      if (count == 0) continue;  // e.g. a line through an edge with nothing to mirror
      const double a = 1.0 / count;
      for (int p = 0; p < count; ++p) {
        sum_a[partners[p]] += a;
        sum_a2[partners[p]] += a * a;
        for (int q = 0; q < count; ++q)
          if (q != p) pair[partners[p]][partners[q]] += a * a;
      }
    }
    for (std::uint32_t b = first; b < last; ++b) {
      const std::uint32_t r = b - first;
      if (sum_a[r] == 0.0) continue;
      g.slot[b] = static_cast<std::uint32_t>(g.local_weight.size());
      g.local_weight.push_back(1.0 + sum_a2[r]);
      g.sum_weight.push_back(1.0 + sum_a[r]);
      for (std::uint32_t c = 0; c < last - first; ++c) {
        if (pair[r][c] == 0.0) continue;
        g.cross_end.push_back(first + c);
        g.cross_weight.push_back(pair[r][c]);
      }
      g.cross_begin.push_back(static_cast<std::uint32_t>(g.cross_end.size()));
    }
  }
  g.mate_slot.resize(bonds.num_bond_ends());
  for (std::uint32_t b = 0; b < bonds.num_bond_ends(); ++b) g.mate_slot[b] = g.slot[bonds.mate(b)];
}

std::size_t count_pairs(const BondTable& bonds) {
  std::size_t intact = 0;
  for (auto s : bonds.state) intact += (s == kIntact);
  return intact / 2;
}

BondConstants make_bond_constants(double radius,
                                  const std::vector<material::SpringConstants>& ply_springs,
                                  const std::vector<double>& ply_angles) {
  BondConstants c;
  c.num_plies = static_cast<int>(ply_springs.size());
  c.k.resize(ply_springs.size() * kNumDirections);
  c.T.resize(ply_springs.size() * kNumDirections);
  c.rest_length[0] = 2.0 * radius;
  c.rest_length[1] = 2.0 * std::sqrt(2.0) * radius;
  c.nonlocal = false;
  for (std::size_t p = 0; p < ply_springs.size(); ++p) {
    for (int d = 0; d < kNumDirections; ++d) {
      const auto family = family_in_ply(d, ply_angles[p]);
      c.k[p * kNumDirections + d] = ply_springs[p].k_of(family);
      c.T[p * kNumDirections + d] = ply_springs[p].T_of(family);
      if (ply_springs[p].T_of(family) != 0.0) c.nonlocal = true;
    }
  }
  for (int d = 0; d < kNumDirections; ++d) {
    c.offset[d][0] = kDirections[d].dx * 2.0 * radius;
    c.offset[d][1] = kDirections[d].dy * 2.0 * radius;
    c.offset[d][2] = kDirections[d].dz * 2.0 * radius;
  }
  return c;
}

}  // namespace lpm::bonds
