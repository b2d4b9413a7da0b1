#pragma once
// Energy criterion (docs/theory.md §9): the critical stretch at which the bonds cut by a crack
// plane have stored the plane's critical energy release rate. Config keys: docs/config.md
// "Failure criteria".
#include "lpm/config/json_reader.hpp"
#include "lpm/failure/criteria/ply_properties.hpp"

namespace lpm::failure {

struct EnergyCriterion {
  static constexpr const char* kName = "energy";
  double G1c = 0;  // mode I
  double G2c = 0;  // mode II (defaults to G1c)

  static EnergyCriterion parse_ply(config::JsonObject& block);
  static EnergyCriterion parse_interface(config::JsonObject& block);
  /// Fibre and transverse bonds: the plane normal to their axis, mode I; diagonals: the weaker of
  /// the two planes they cross, mode II.
  double ply_stretch(const PlyProperties& ply, material::Family family, double radius) const;
  /// The interface plane (normal to z in both plies): normal bonds mode I, inclined bonds mode II,
  /// the mean of the two plies' values.
  double interface_stretch(const PlyProperties& i, const PlyProperties& j, bool normal,
                           double radius) const;
};

}  // namespace lpm::failure
