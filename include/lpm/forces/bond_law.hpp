#pragma once
// The LPM bond law (docs/theory.md §2, §5) as small inline functions; the loops live in forces.hpp.
#include <cmath>

namespace lpm::forces {

/// ΔL = |ξ + η| − L0 for reference bond vector ξ and relative displacement η (geometrically exact).
inline double bond_elongation(const double* xi, double eta_x, double eta_y, double eta_z,
                              double rest_length, double* unit) {
  const double rx = xi[0] + eta_x, ry = xi[1] + eta_y, rz = xi[2] + eta_z;
  const double length = std::sqrt(rx * rx + ry * ry + rz * rz);
  const double inv = 1.0 / length;
  unit[0] = rx * inv;
  unit[1] = ry * inv;
  unit[2] = rz * inv;
  return length - rest_length;
}

/// The local part of the tension of bond ij: ¼(kⁱ + kʲ) ΔL (all of it when every T = 0).
inline double local_tension(double k_i, double k_j, double elongation) {
  return 0.25 * (k_i + k_j) * elongation;
}

/// Tension of bond ij: ∂E/∂ΔL_ij with each end's own constants and shell sums S, W.
inline double bond_tension(double k_i, double k_j, double T_i, double T_j, double elongation,
                           double S_i, double W_i, double S_j, double W_j) {
  return local_tension(k_i, k_j, elongation) + 0.25 * (T_i * S_i + W_i + T_j * S_j + W_j);
}

/// The same with surface-correction weights w (1 or 2) at each end: every constant of an end and
/// its shell-sum term scale with its weight (docs/surface_correction.md). w = 1 is bond_tension.
inline double weighted_bond_tension(double w_i, double w_j, double k_i, double k_j, double T_i,
                                    double T_j, double elongation, double S_i, double W_i,
                                    double S_j, double W_j) {
  return bond_tension(w_i * k_i, w_j * k_j, w_i * T_i, w_j * T_j, elongation, S_i, w_i * W_i, S_j,
                      w_j * W_j);
}

/// Energy of one particle's shell: ½ Σ k δl² + ½ W S with δl = ΔL/2 (Σ k δl² accumulated by the
/// caller).
inline double shell_energy(double sum_k_half_elongation_sq, double S, double W) {
  return 0.5 * sum_k_half_elongation_sq + 0.5 * W * S;
}

}  // namespace lpm::forces
