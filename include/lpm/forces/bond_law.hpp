#pragma once
// The LPM bond (docs/theory.md §2, §5) in one place: its geometry (bond vector, length,
// elongation, stretch, unit direction) and the bond law (tension and the coefficients of its
// derivatives), as small inline functions. The loops live in forces.cpp; the failure check
// (failure.cpp), the ADR masses (solver/equilibrium.cpp) and the tangent use these.
#include <cmath>
#include <cstddef>

namespace lpm::forces {

// ---- Geometry ----------------------------------------------------------------------------------

/// The current bond vector r = ξ + η of reference bond vector ξ and relative displacement
/// η = u_j − u_i, and its length |r| (geometrically exact).
struct BondVector {
  double x, y, z, length;
};

inline BondVector bond_vector(double xi_x, double xi_y, double xi_z, double eta_x, double eta_y,
                              double eta_z) {
  const double rx = xi_x + eta_x, ry = xi_y + eta_y, rz = xi_z + eta_z;
  return {rx, ry, rz, std::sqrt(rx * rx + ry * ry + rz * rz)};
}

/// The bond vector from particle i to particle j (u: 3 displacements per particle).
inline BondVector bond_vector(const double* xi, const double* u, std::size_t i, std::size_t j) {
  return bond_vector(xi[0], xi[1], xi[2], u[3 * j] - u[3 * i], u[3 * j + 1] - u[3 * i + 1],
                     u[3 * j + 2] - u[3 * i + 2]);
}

/// Elongation ΔL = |r| − L0.
inline double elongation(const BondVector& r, double rest_length) {
  return r.length - rest_length;
}

/// Stretch ΔL / L0: what the failure criteria's critical stretches bound.
inline double stretch(const BondVector& r, double rest_length) {
  return (r.length - rest_length) / rest_length;
}

/// ΔL = |ξ + η| − L0, and the unit vector of ξ + η in `unit`.
inline double bond_elongation(const double* xi, double eta_x, double eta_y, double eta_z,
                              double rest_length, double* unit) {
  const BondVector r = bond_vector(xi[0], xi[1], xi[2], eta_x, eta_y, eta_z);
  const double inv = 1.0 / r.length;
  unit[0] = r.x * inv;
  unit[1] = r.y * inv;
  unit[2] = r.z * inv;
  return elongation(r, rest_length);
}

// ---- The bond law ------------------------------------------------------------------------------
// Each end i of bond ij holds the constants of its own ply, kⁱ and Tⁱ, for the half bond
// δl = ΔL/2, and a surface-correction weight wⁱ (1, or 2 where the end stands in for its missing
// collinear twin: docs/surface_correction.md) that scales them and its shell-sum terms. With the
// per-shell sums Sⁱ = Σ_m w_m δl_m and Wⁱ = Σ_m w_m T_m δl_m of each end (forces.hpp, pass 1):
//   F = ¼(wⁱkⁱ + wʲkʲ) ΔL + ¼(wⁱTⁱSⁱ + wⁱWⁱ + wʲTʲSʲ + wʲWʲ).
// The mirror rule splits w into a local and a shell-sum weight and adds cross terms
// (ghost_bond_tension).

/// Bond ij's share of a constant c held by both ends: ¼(wⁱcⁱ + wʲcʲ). Of the k: the local
/// springs' ∂F/∂ΔL.
inline double bond_constant(double w_i, double w_j, double c_i, double c_j) {
  return 0.25 * (w_i * c_i + w_j * c_j);
}

/// ∂F_b/∂ΔL_m for two bonds b, m of one shell meeting at an end where b has weight w_b and m has
/// w_m: ⅛ w_b w_m (T_b + T_m) (docs/theory.md §5), the nonlocal coupling.
inline double shell_coupling(double w_b, double w_m, double T_b, double T_m) {
  return 0.125 * w_b * w_m * (T_b + T_m);
}

/// The local part of the tension of bond ij: ¼(kⁱ + kʲ) ΔL (all of it when every T = 0).
inline double local_tension(double k_i, double k_j, double elongation) {
  return bond_constant(1.0, 1.0, k_i, k_j) * elongation;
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

/// The mirror free-face rule (docs/surface_correction.md): separate weights of each end on its
/// local spring (wk) and on its shell-sum terms (ws), and each end's cross sum X = Σ_c x_c δl_c
/// over the bond ends of its particle it shares ghosts with, which adds ½(kⁱXⁱ + kʲXʲ). wk = ws = w
/// and X = 0 is weighted_bond_tension.
inline double ghost_bond_tension(double wk_i, double wk_j, double ws_i, double ws_j, double k_i,
                                 double k_j, double T_i, double T_j, double elongation, double S_i,
                                 double W_i, double S_j, double W_j, double X_i, double X_j) {
  return bond_tension(wk_i * k_i, wk_j * k_j, ws_i * T_i, ws_j * T_j, elongation, S_i, ws_i * W_i,
                      S_j, ws_j * W_j) +
         0.5 * (k_i * X_i + k_j * X_j);
}

/// Energy of one particle's shell: ½ Σ k δl² + ½ W S with δl = ΔL/2 (Σ k δl² accumulated by the
/// caller).
inline double shell_energy(double sum_k_half_elongation_sq, double S, double W) {
  return 0.5 * sum_k_half_elongation_sq + 0.5 * W * S;
}

}  // namespace lpm::forces
