#pragma once
// Orthotropic ply elasticity: engineering constants → stiffness matrix C (docs/theory.md §3).
// Voigt order 11, 22, 33, 23, 13, 12 with engineering shear strains, so C44 = G23, C55 = G13,
// C66 = G12.
#include <Eigen/Dense>
#include <string>

namespace lpm::material {

using Stiffness = Eigen::Matrix<double, 6, 6>;

struct EngineeringConstants {
  double E1 = 0, E2 = 0, E3 = 0;
  double G12 = 0, G13 = 0, G23 = 0;
  double nu12 = 0, nu13 = 0, nu23 = 0;

  static EngineeringConstants isotropic(double E, double nu);
  /// E2 = E3, G12 = G13, nu12 = nu13: the usual fibre-reinforced ply (fibre along 1).
  bool transversely_isotropic() const;
};

/// Compliance matrix S (Voigt). No checks.
Stiffness compliance_matrix(const EngineeringConstants& c);

/// Empty when the constants describe a positive-definite material, otherwise the first condition
/// that fails, e.g. "1 - nu12*nu21 = -0.3 must be > 0".
std::string positive_definiteness_violation(const EngineeringConstants& c);

/// C = S⁻¹. Throws InputError (message prefixed by `where`) if C is not positive definite.
Stiffness stiffness_matrix(const EngineeringConstants& c, const std::string& where = "material");

/// Stiffness of a ply rotated by `angle_degrees` about axis 3 (laminate normal z): the matrix
/// that maps global strains to global stresses.
Stiffness rotate_about_z(const Stiffness& C, double angle_degrees);

}  // namespace lpm::material
