#include "lpm/lattice/cell_list.hpp"

#include <limits>

namespace lpm::lattice {

CellList::CellList(const std::vector<double>& positions, std::size_t count, double cutoff)
    : positions_(positions), cutoff_(cutoff) {
  double hi[3];
  for (int a = 0; a < 3; ++a) {
    lo_[a] = std::numeric_limits<double>::max();
    hi[a] = std::numeric_limits<double>::lowest();
  }
  for (std::size_t i = 0; i < count; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo_[a] = std::min(lo_[a], positions[3 * i + a]);
      hi[a] = std::max(hi[a], positions[3 * i + a]);
    }
  }
  if (count == 0)
    for (int a = 0; a < 3; ++a) lo_[a] = hi[a] = 0;
  for (int a = 0; a < 3; ++a)
    n_[a] = std::max(1, static_cast<int>(std::floor((hi[a] - lo_[a]) / cutoff_)) + 1);
  const std::int64_t cells = static_cast<std::int64_t>(n_[0]) * n_[1] * n_[2];
  cell_begin_.assign(static_cast<std::size_t>(cells) + 1, 0);
  std::vector<std::int64_t> cell_index(count);
  int c[3];
  for (std::size_t i = 0; i < count; ++i) {
    cell_index[i] =
        cell_of(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], &c[0], &c[1], &c[2]);
    ++cell_begin_[cell_index[i] + 1];
  }
  for (std::int64_t k = 0; k < cells; ++k) cell_begin_[k + 1] += cell_begin_[k];
  cell_points_.resize(count);
  std::vector<std::int32_t> fill(cell_begin_.begin(), cell_begin_.end() - 1);
  for (std::size_t i = 0; i < count; ++i)
    cell_points_[fill[cell_index[i]]++] = static_cast<std::int32_t>(i);
}

std::int64_t CellList::cell_of(double x, double y, double z, int* cx, int* cy, int* cz) const {
  const double p[3] = {x, y, z};
  int* out[3] = {cx, cy, cz};
  for (int a = 0; a < 3; ++a) {
    int k = static_cast<int>(std::floor((p[a] - lo_[a]) / cutoff_));
    *out[a] = std::clamp(k, 0, n_[a] - 1);
  }
  return (static_cast<std::int64_t>(*cz) * n_[1] + *cy) * n_[0] + *cx;
}

}  // namespace lpm::lattice
