#pragma once
// The 18 bond directions of the simple-cubic lattice (docs/theory.md §1) and which ply family a
// direction belongs to for a 0° or 90° ply (docs/theory.md §6).
#include <array>
#include <cstdint>

#include "lpm/material/spring_constants.hpp"

namespace lpm::bonds {

inline constexpr int kNumDirections = 18;
inline constexpr int kNumShells = 2;

struct Direction {
  std::int8_t dx, dy, dz;  // lattice offset in units of the spacing 2R
  std::uint8_t shell;      // 0 = nearest (L0 = 2R), 1 = second (L0 = 2√2 R)
};

/// Opposite directions are adjacent: opposite(d) == d ^ 1.
inline constexpr std::array<Direction, kNumDirections> kDirections{{
    {1, 0, 0, 0},
    {-1, 0, 0, 0},
    {0, 1, 0, 0},
    {0, -1, 0, 0},
    {0, 0, 1, 0},
    {0, 0, -1, 0},
    {1, 1, 0, 1},
    {-1, -1, 0, 1},
    {1, -1, 0, 1},
    {-1, 1, 0, 1},
    {1, 0, 1, 1},
    {-1, 0, -1, 1},
    {1, 0, -1, 1},
    {-1, 0, 1, 1},
    {0, 1, 1, 1},
    {0, -1, -1, 1},
    {0, 1, -1, 1},
    {0, -1, 1, 1},
}};

constexpr int opposite(int direction) {
  return direction ^ 1;
}
constexpr int shell_of(int direction) {
  return kDirections[direction].shell;
}

/// Index of the lattice offset (dx,dy,dz), or -1 if it is not a bond direction.
int direction_index(int dx, int dy, int dz);

/// Family of `direction` in a ply whose fibre is at `angle_degrees` about z. Only 0 and 90 (mod
/// 180) give lattices that coincide with the global one; other angles throw InputError.
material::Family family_in_ply(int direction, double angle_degrees);

/// True if the angle is one the coinciding-lattice model supports (0 or 90 modulo 180).
bool angle_supported(double angle_degrees);

}  // namespace lpm::bonds
