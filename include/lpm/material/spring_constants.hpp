#pragma once
// LPM spring constants from a stiffness matrix (docs/theory.md §3) and the lattice stability
// condition (docs/theory.md §4).
#include <array>
#include <string>

#include "lpm/material/orthotropic.hpp"

namespace lpm::material {

/// Bond families in the ply's own frame (axis 1 = fibre). docs/theory.md §1.
enum class Family : unsigned char { a1 = 0, a2 = 1, a3 = 2, d12 = 3, d13 = 4, d23 = 5 };
inline constexpr int kNumFamilies = 6;
const char* family_name(Family f);

/// How the three free nonlocal parameters are fixed (docs/theory.md §3).
enum class Closure { tensor, cyclic };

/// Local k and nonlocal T per family; the paper's k1,k3,k5,k7,k11,k15 and T1,...,T15.
struct SpringConstants {
  std::array<double, kNumFamilies> k{};
  std::array<double, kNumFamilies> T{};
  double k_of(Family f) const { return k[static_cast<int>(f)]; }
  double T_of(Family f) const { return T[static_cast<int>(f)]; }
  bool all_T_zero() const;
};

/// The six k and six T for particle radius R.
SpringConstants spring_constants(const Stiffness& C, double radius, Closure closure);

/// Empty if k1, k3, k5 > 0 (no negative-energy checkerboard mode); otherwise a message naming
/// the constant and its value and, for transversely isotropic plies, the condition G23 > G12/2.
std::string stability_violation(const SpringConstants& s, const EngineeringConstants& c);

/// min(k1,k3,k5)/max(k1,k3,k5): how far the ply is from the stability limit (0 = at the limit).
double stability_margin(const SpringConstants& s);

}  // namespace lpm::material
