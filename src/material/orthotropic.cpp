#include "lpm/material/orthotropic.hpp"

#include <cmath>
#include <sstream>

#include "lpm/core/error.hpp"

namespace lpm::material {

EngineeringConstants EngineeringConstants::isotropic(double E, double nu) {
  const double G = E / (2.0 * (1.0 + nu));
  return {E, E, E, G, G, G, nu, nu, nu};
}

bool EngineeringConstants::transversely_isotropic() const {
  auto same = [](double a, double b) {
    return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b));
  };
  return same(E2, E3) && same(G12, G13) && same(nu12, nu13);
}

Stiffness compliance_matrix(const EngineeringConstants& c) {
  Stiffness S = Stiffness::Zero();
  S(0, 0) = 1.0 / c.E1;
  S(1, 1) = 1.0 / c.E2;
  S(2, 2) = 1.0 / c.E3;
  S(0, 1) = S(1, 0) = -c.nu12 / c.E1;
  S(0, 2) = S(2, 0) = -c.nu13 / c.E1;
  S(1, 2) = S(2, 1) = -c.nu23 / c.E2;
  S(3, 3) = 1.0 / c.G23;
  S(4, 4) = 1.0 / c.G13;
  S(5, 5) = 1.0 / c.G12;
  return S;
}

std::string positive_definiteness_violation(const EngineeringConstants& c) {
  std::ostringstream why;
  const std::pair<const char*, double> moduli[] = {{"E1", c.E1},   {"E2", c.E2},   {"E3", c.E3},
                                                   {"G12", c.G12}, {"G13", c.G13}, {"G23", c.G23}};
  for (const auto& [name, value] : moduli) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      why << name << " = " << value << " must be a positive number";
      return why.str();
    }
  }
  const double nu21 = c.nu12 * c.E2 / c.E1, nu31 = c.nu13 * c.E3 / c.E1,
               nu32 = c.nu23 * c.E3 / c.E2;
  const std::pair<const char*, double> pairs[] = {{"1 - nu12*nu21", 1.0 - c.nu12 * nu21},
                                                  {"1 - nu13*nu31", 1.0 - c.nu13 * nu31},
                                                  {"1 - nu23*nu32", 1.0 - c.nu23 * nu32}};
  for (const auto& [name, value] : pairs) {
    if (!(value > 0.0)) {
      why << name << " = " << value << " must be > 0 (Poisson's ratio too large for these moduli)";
      return why.str();
    }
  }
  const double det =
      1.0 - c.nu12 * nu21 - c.nu13 * nu31 - c.nu23 * nu32 - 2.0 * nu21 * nu32 * c.nu13;
  if (!(det > 0.0)) {
    why << "1 - nu12*nu21 - nu13*nu31 - nu23*nu32 - 2*nu21*nu32*nu13 = " << det
        << " must be > 0 (the Poisson's ratios together make C indefinite)";
    return why.str();
  }
  return {};
}

Stiffness stiffness_matrix(const EngineeringConstants& c, const std::string& where) {
  if (auto why = positive_definiteness_violation(c); !why.empty()) {
    throw InputError(where + ": stiffness matrix is not positive definite: " + why);
  }
  const Stiffness C = compliance_matrix(c).inverse();
  Eigen::LLT<Stiffness> llt(C);
  if (llt.info() != Eigen::Success) {
    throw InputError(where + ": stiffness matrix is not positive definite (Cholesky failed)");
  }
  return C;
}

Stiffness rotate_about_z(const Stiffness& C, double angle_degrees) {
  // Bond-transformation (Voigt, engineering shear) for a rotation of the material axes by theta
  // about 3: global stress = T⁻¹ ... expressed through the full 4th-order tensor for clarity.
  const double t = angle_degrees * M_PI / 180.0;
  const double cs = std::cos(t), sn = std::sin(t);
  Eigen::Matrix3d Q;
  Q << cs, -sn, 0, sn, cs, 0, 0, 0, 1;  // columns: material axes in global coordinates
  static constexpr int voigt[3][3] = {{0, 5, 4}, {5, 1, 3}, {4, 3, 2}};
  auto Cm = [&](int i, int j, int k, int l) { return C(voigt[i][j], voigt[k][l]); };
  Stiffness G = Stiffness::Zero();
  static constexpr int pairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  for (int I = 0; I < 6; ++I) {
    for (int J = 0; J < 6; ++J) {
      const int i = pairs[I][0], j = pairs[I][1], k = pairs[J][0], l = pairs[J][1];
      double sum = 0.0;
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q)
          for (int r = 0; r < 3; ++r)
            for (int s = 0; s < 3; ++s)
              sum += Q(i, p) * Q(j, q) * Q(k, r) * Q(l, s) * Cm(p, q, r, s);
      G(I, J) = sum;
    }
  }
  return G;
}

}  // namespace lpm::material
