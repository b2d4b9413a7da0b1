#include "lpm/failure/criteria/strength.hpp"

namespace lpm::failure {

using material::Family;

StrengthCriterion StrengthCriterion::parse_ply(config::JsonObject& f) {
  StrengthCriterion c;
  c.Xt = f.positive("Xt");
  c.Yt = f.positive("Yt");
  c.S12 = f.positive("S12");
  c.Zt = f.positive("Zt", c.Yt);
  c.S13 = f.positive("S13", c.S12);
  c.S23 = f.positive("S23", c.S12);
  return c;
}

StrengthCriterion StrengthCriterion::parse_interface(config::JsonObject& f) {
  StrengthCriterion c;
  c.Zt = f.positive("Zt");
  c.S13 = f.positive("S13");
  return c;
}

double StrengthCriterion::ply_stretch(const PlyProperties& ply, Family family, double) const {
  const auto& e = ply.constants;
  switch (family) {
    case Family::a1:
      return Xt / e.E1;
    case Family::a2:
      return Yt / e.E2;
    case Family::a3:
      return Zt / e.E3;
    case Family::d12:
      return S12 / (2 * e.G12);
    case Family::d13:
      return S13 / (2 * e.G13);
    case Family::d23:
      return S23 / (2 * e.G23);
  }
  return 0.0;
}

double StrengthCriterion::interface_stretch(const PlyProperties& i, const PlyProperties& j,
                                            bool normal, double) const {
  const auto& ei = i.constants;
  const auto& ej = j.constants;
  if (normal) return Zt / (0.5 * (ei.E3 + ej.E3));
  // Inclined interface bonds carry the interlaminar shear.
  const double G = 0.25 * (ei.G13 + ei.G23 + ej.G13 + ej.G23);
  return S13 / (2 * G);
}

}  // namespace lpm::failure
