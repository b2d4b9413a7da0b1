#include "lpm/bonds/directions.hpp"

#include <cmath>
#include <cstdlib>
#include <string>

#include "lpm/core/error.hpp"

namespace lpm::bonds {

int direction_index(int dx, int dy, int dz) {
  for (int d = 0; d < kNumDirections; ++d) {
    const auto& dir = kDirections[d];
    if (dir.dx == dx && dir.dy == dy && dir.dz == dz) return d;
  }
  return -1;
}

bool angle_supported(double angle_degrees) {
  const double r = std::fmod(std::abs(angle_degrees), 90.0);
  return r < 1e-9 || 90.0 - r < 1e-9;
}

material::Family family_in_ply(int direction, double angle_degrees) {
  if (!angle_supported(angle_degrees)) {
    throw InputError("ply angle " + std::to_string(angle_degrees) +
                     "° is not supported yet: only 0° and 90° plies (whose rotated lattices "
                     "coincide with the global one, docs/theory.md §6) are implemented");
  }
  const auto& dir = kDirections[direction];
  // Rotate the offset into the material frame: m1 along the fibre, m2 in-plane transverse.
  const bool rotated = std::lround(std::abs(angle_degrees) / 90.0) % 2 == 1;
  const int m1 = rotated ? dir.dy : dir.dx;
  const int m2 = rotated ? dir.dx : dir.dy;
  const int m3 = dir.dz;
  using material::Family;
  if (dir.shell == 0) return m1 != 0 ? Family::a1 : (m2 != 0 ? Family::a2 : Family::a3);
  if (m3 == 0) return Family::d12;
  return m1 != 0 ? Family::d13 : Family::d23;
}

}  // namespace lpm::bonds
