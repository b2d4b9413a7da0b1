#pragma once
// Boundary groups of a tension coupon L × W × T along x: rollers at both ends (x only), two pins
// against rigid-body motion (z on the left end's bottom row, y on a column at the left end's
// middle), the right end pulled by `pull` along x; the loaded group is called "right".
#include <nlohmann/json.hpp>

namespace lpm::test {

inline nlohmann::json roller_coupon_boundary(double R, double W, double T, double pull) {
  const double h = 2 * R;
  return {{{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x"}}},
          {{"name", "pin_z"}, {"region", {{"box", {{0, 0, 0}, {h, W, h / 2}}}}}, {"fix", {"z"}}},
          {{"name", "pin_y"},
           {"region", {{"box", {{0, W / 2 - h, 0}, {h, W / 2, T}}}}},
           {"fix", {"y"}}},
          {{"name", "right"}, {"region", {{"face", "x+"}}}, {"displacement", {{"x", pull}}}}};
}

}  // namespace lpm::test
