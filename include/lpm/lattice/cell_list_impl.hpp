#pragma once
#include <algorithm>
#include <cmath>

namespace lpm::lattice {

template <class Visit>
void CellList::for_each_neighbour(std::size_t i, Visit&& visit,
                                  std::vector<std::int32_t>& scratch) const {
  const double* p = &positions_[3 * i];
  int c[3];
  cell_of(p[0], p[1], p[2], &c[0], &c[1], &c[2]);
  scratch.clear();
  const double cutoff2 = cutoff_ * cutoff_;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = c[0] + dx, y = c[1] + dy, z = c[2] + dz;
        if (x < 0 || y < 0 || z < 0 || x >= n_[0] || y >= n_[1] || z >= n_[2]) continue;
        const std::int64_t cell = (static_cast<std::int64_t>(z) * n_[1] + y) * n_[0] + x;
        for (std::int32_t k = cell_begin_[cell]; k < cell_begin_[cell + 1]; ++k) {
          const std::int32_t j = cell_points_[k];
          if (static_cast<std::size_t>(j) == i) continue;
          const double* q = &positions_[3 * static_cast<std::size_t>(j)];
          const double d2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                            (q[2] - p[2]) * (q[2] - p[2]);
          if (d2 <= cutoff2) scratch.push_back(j);
        }
      }
    }
  }
  std::sort(scratch.begin(), scratch.end());
  for (const std::int32_t j : scratch) {
    const double* q = &positions_[3 * static_cast<std::size_t>(j)];
    visit(static_cast<std::size_t>(j),
          std::sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                    (q[2] - p[2]) * (q[2] - p[2])));
  }
}

}  // namespace lpm::lattice
