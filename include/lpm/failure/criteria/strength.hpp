#pragma once
// Strength criterion (docs/theory.md §9): a bond breaks at the stretch where the uniaxial stress
// of its family reaches the ply's strength. Config keys: docs/config.md "Failure criteria".
#include "lpm/config/json_reader.hpp"
#include "lpm/failure/criteria/ply_properties.hpp"

namespace lpm::failure {

struct StrengthCriterion {
  static constexpr const char* kName = "strength";
  // Ply: Xt, Yt, S12 (Zt, S13, S23 default to Yt, S12, S12). Interface: Zt, S13.
  double Xt = 0, Yt = 0, Zt = 0, S12 = 0, S13 = 0, S23 = 0;

  static StrengthCriterion parse_ply(config::JsonObject& block);
  static StrengthCriterion parse_interface(config::JsonObject& block);
  /// Fibre bonds Xt/E1, transverse Yt/E2 and Zt/E3, diagonals S_ab/(2 G_ab).
  double ply_stretch(const PlyProperties& ply, material::Family family, double radius) const;
  /// Normal (±z) bonds Zt over the mean E3; inclined bonds S13/(2G) with G the mean out-of-plane
  /// shear modulus of both plies.
  double interface_stretch(const PlyProperties& i, const PlyProperties& j, bool normal,
                           double radius) const;
};

}  // namespace lpm::failure
