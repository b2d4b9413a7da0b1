#include "lpm/failure/criteria/energy.hpp"

#include <algorithm>
#include <cmath>

namespace lpm::failure {

using material::Family;

namespace {

// A crack plane normal to material axis n cuts, per 4R² of area, one axial bond and four
// diagonals: G_c·4R² = R² s_c² (k_n + 4 k_d + 4 k_d') (docs/theory.md §9).
double energy_stretch(const material::SpringConstants& s, int normal_axis, double Gc) {
  double k_sum = 0;
  switch (normal_axis) {
    case 0:
      k_sum = s.k[0] + 4 * s.k[3] + 4 * s.k[4];
      break;  // k1 + 4k7 + 4k11
    case 1:
      k_sum = s.k[1] + 4 * s.k[3] + 4 * s.k[5];
      break;  // k3 + 4k7 + 4k15
    default:
      k_sum = s.k[2] + 4 * s.k[4] + 4 * s.k[5];
      break;  // k5 + 4k11 + 4k15
  }
  // The R dependence enters through the k (∝ R): s_c ∝ R^(-1/2).
  return std::sqrt(4.0 * Gc / k_sum);
}

EnergyCriterion parse(config::JsonObject& f) {
  EnergyCriterion c;
  c.G1c = f.positive("G1c");
  c.G2c = f.positive("G2c", c.G1c);
  return c;
}

}  // namespace

EnergyCriterion EnergyCriterion::parse_ply(config::JsonObject& f) {
  return parse(f);
}

EnergyCriterion EnergyCriterion::parse_interface(config::JsonObject& f) {
  return parse(f);
}

double EnergyCriterion::ply_stretch(const PlyProperties& ply, Family family, double) const {
  const auto& s = ply.springs;
  const double fibre_G = G1c;  // (a dedicated fibre toughness would go here)
  switch (family) {
    case Family::a1:
      return energy_stretch(s, 0, fibre_G);
    case Family::a2:
      return energy_stretch(s, 1, G1c);
    case Family::a3:
      return energy_stretch(s, 2, G1c);
    case Family::d12:
      return std::min(energy_stretch(s, 0, G2c), energy_stretch(s, 1, G2c));
    case Family::d13:
      return std::min(energy_stretch(s, 0, G2c), energy_stretch(s, 2, G2c));
    case Family::d23:
      return std::min(energy_stretch(s, 1, G2c), energy_stretch(s, 2, G2c));
  }
  return 0.0;
}

double EnergyCriterion::interface_stretch(const PlyProperties& i, const PlyProperties& j,
                                          bool normal, double) const {
  const double Gc = normal ? G1c : G2c;
  return 0.5 * (energy_stretch(i.springs, 2, Gc) + energy_stretch(j.springs, 2, Gc));
}

}  // namespace lpm::failure
