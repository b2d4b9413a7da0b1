#pragma once
// Stretch criterion: the critical stretches are given directly, per family group. Config keys:
// docs/config.md "Failure criteria".
#include "lpm/config/json_reader.hpp"
#include "lpm/failure/criteria/ply_properties.hpp"

namespace lpm::failure {

struct StretchCriterion {
  static constexpr const char* kName = "stretch";
  // Ply: fibre (a1), transverse (a2, a3), shear (diagonals). Interface: transverse (normal
  // bonds), shear (inclined; defaults to transverse).
  double fibre = 0, transverse = 0, shear = 0;

  static StretchCriterion parse_ply(config::JsonObject& block);
  static StretchCriterion parse_interface(config::JsonObject& block);
  double ply_stretch(const PlyProperties& ply, material::Family family, double radius) const;
  double interface_stretch(const PlyProperties& i, const PlyProperties& j, bool normal,
                           double radius) const;
};

}  // namespace lpm::failure
