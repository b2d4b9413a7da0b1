#include "lpm/material/spring_constants.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace lpm::material {

const char* family_name(Family f) {
  static constexpr const char* names[] = {"a1", "a2", "a3", "d12", "d13", "d23"};
  return names[static_cast<int>(f)];
}

bool SpringConstants::all_T_zero() const {
  return std::all_of(T.begin(), T.end(), [](double t) { return t == 0.0; });
}

SpringConstants spring_constants(const Stiffness& C, double radius, Closure closure) {
  const double R4 = 4.0 * radius;
  SpringConstants s;
  // Local springs: unique (docs/theory.md §3, paper's Eq. 6).
  s.k[0] = R4 * (C(0, 0) - C(0, 1) - C(0, 2) + C(1, 2) - C(3, 3));
  s.k[1] = R4 * (C(1, 1) - C(0, 1) - C(1, 2) + C(0, 2) - C(4, 4));
  s.k[2] = R4 * (C(2, 2) - C(0, 2) - C(1, 2) + C(0, 1) - C(5, 5));
  s.k[3] = R4 * C(5, 5);
  s.k[4] = R4 * C(4, 4);
  s.k[5] = R4 * C(3, 3);
  // Nonlocal: only a = C12-C66, b = C13-C55, c = C23-C44 are fixed by C; a closure supplies the
  // rest.
  const double a = C(0, 1) - C(5, 5), b = C(0, 2) - C(4, 4), c = C(1, 2) - C(3, 3);
  const double R2 = 2.0 * radius;
  if (closure == Closure::tensor) {
    const double alpha1 = R2 * (7 * a + 7 * b - 11 * c) / 27.0;
    const double alpha2 = R2 * (7 * a - 11 * b + 7 * c) / 27.0;
    const double alpha3 = R2 * (-11 * a + 7 * b + 7 * c) / 27.0;
    s.T = {alpha1,
           alpha2,
           alpha3,
           0.5 * (alpha1 + alpha2),
           0.5 * (alpha1 + alpha3),
           0.5 * (alpha2 + alpha3)};
  } else {
    const double t1 = R2 * (61 * a - 11 * b - 29 * c) / 189.0;
    const double t3 = R2 * (-11 * a - 29 * b + 61 * c) / 189.0;
    const double t5 = R2 * (-29 * a + 61 * b - 11 * c) / 189.0;
    s.T = {t1, t3, t5, t1, t5, t3};  // T7 = T1, T11 = T5, T15 = T3
  }
  return s;
}

std::string stability_violation(const SpringConstants& s, const EngineeringConstants& c) {
  static constexpr const char* names[] = {"k1", "k3", "k5"};
  for (int f = 0; f < 3; ++f) {
    if (!(s.k[f] > 0.0)) {
      std::ostringstream why;
      why << names[f] << " = " << s.k[f]
          << " is not positive: the lattice would have a negative-energy checkerboard mode "
             "(docs/theory.md §4) and relaxation would diverge";
      if (c.transversely_isotropic() && f > 0) {
        // k3 = k5 = 4R(C22 − C23 − G12) and C22 − C23 = E2/(1 + nu23) = 2·G23 for a transversely
        // isotropic ply whose G23 is consistent with E2 and nu23.
        const double g23_effective = 0.5 * c.E2 / (1.0 + c.nu23);
        why << "; for a transversely isotropic ply this needs G23 > G12/2 with G23 = "
               "E2/(2(1+nu23)) = "
            << g23_effective << " (given G23 = " << c.G23 << ") and G12/2 = " << 0.5 * c.G12;
      }
      return why.str();
    }
  }
  return {};
}

double stability_margin(const SpringConstants& s) {
  const double lo = std::min({s.k[0], s.k[1], s.k[2]});
  const double hi = std::max({s.k[0], s.k[1], s.k[2]});
  return hi > 0 ? lo / hi : 0.0;
}

}  // namespace lpm::material
