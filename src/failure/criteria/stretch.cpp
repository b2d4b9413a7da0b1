#include "lpm/failure/criteria/stretch.hpp"

namespace lpm::failure {

using material::Family;

StretchCriterion StretchCriterion::parse_ply(config::JsonObject& f) {
  StretchCriterion c;
  c.fibre = f.positive("fibre");
  c.transverse = f.positive("transverse");
  c.shear = f.positive("shear");
  return c;
}

StretchCriterion StretchCriterion::parse_interface(config::JsonObject& f) {
  StretchCriterion c;
  c.transverse = f.positive("transverse");
  c.shear = f.positive("shear", c.transverse);
  c.fibre = c.transverse;
  return c;
}

double StretchCriterion::ply_stretch(const PlyProperties&, Family family, double) const {
  switch (family) {
    case Family::a1:
      return fibre;
    case Family::a2:
    case Family::a3:
      return transverse;
    default:
      return shear;
  }
}

double StretchCriterion::interface_stretch(const PlyProperties&, const PlyProperties&, bool normal,
                                           double) const {
  return normal ? transverse : shear;
}

}  // namespace lpm::failure
