// What the free-face rules (lattice.surface_correction) buy on a whole run: a coarse UD 90°
// coupon (4 × 8 particle layers across its section) loses 14 % of its transverse modulus to the
// free-surface layers; with the twin or the mirror rule its modulus is that of the material. The
// reference is E2 itself (uniaxial stress between roller grips), nothing taken from the engine.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "../support/coupon.hpp"
#include "lpm/app/model.hpp"
#include "lpm/app/simulation.hpp"
#include "lpm/config/scene.hpp"

namespace fs = std::filesystem;

namespace {

double coupon_modulus(const std::string& rule) {
  const double R = 0.0625, L = 5.0, W = 1.0, T = 0.5, pull = 0.005;
  nlohmann::json scene = {
      {"title", "ud90 modulus"},
      {"units", "mm-N-MPa"},
      {"lattice", {{"radius", R}, {"surface_correction", rule}}},
      {"materials",
       {{"m",
         {{"E1", 171420},
          {"E2", 9080},
          {"E3", 9080},
          {"G12", 5290},
          {"G13", 5290},
          {"G23", 3500},
          {"nu12", 0.32},
          {"nu13", 0.32},
          {"nu23", 0.30}}}}},
      {"laminate", {{"plies", {{{"material", "m"}, {"angle", 90}, {"thickness", T}}}}}},
      {"specimen", {{"length", L}, {"width", W}}},
      {"boundary", lpm::test::roller_coupon_boundary(R, W, T, pull)},
      {"solver", {{"tolerance", 1e-8}}},
      {"output", {{"vtk_every", 0}, {"checkpoint_every", 0}}}};
  auto model = lpm::app::build_model(lpm::config::parse_scene(scene.dump(), "ud90_modulus.json"));
  lpm::app::RunOptions options;
  options.output_directory =
      fs::temp_directory_path() / ("lpm_surface_" + rule + "_" + std::to_string(::getpid()));
  options.quiet = true;
  options.threads = 2;
  lpm::app::Simulation sim(model, options);
  sim.run();
  int right = -1;
  for (std::size_t g = 0; g < model.boundary.groups.size(); ++g)
    if (model.boundary.groups[g].name == "right") right = static_cast<int>(g);
  REQUIRE(right >= 0);
  const auto& row = sim.history().back();
  const double force = row.group_values[6 * right + 3], ux = row.group_values[6 * right + 0];
  fs::remove_all(options.output_directory);
  const double gauge = L - 2 * R;  // between the centres of the end layers
  return force / (W * T) / (ux / gauge);
}

}  // namespace

TEST_CASE("free-face rules: a coarse UD 90 coupon has the material's transverse modulus") {
  const double E2 = 9080;
  const double plain = coupon_modulus("off"), twin = coupon_modulus("twin"),
               mirror = coupon_modulus("mirror");
  MESSAGE("UD 90 coupon, 4 x 8 layers across: E "
          << plain << " (" << 100 * (plain / E2 - 1) << " %) off, " << twin << " ("
          << 100 * (twin / E2 - 1) << " %) twin, " << mirror << " (" << 100 * (mirror / E2 - 1)
          << " %) mirror");
  CHECK(plain / E2 - 1 < -0.10);  // the free-surface layers are soft
  CHECK(std::abs(twin / E2 - 1) < 0.015);
  CHECK(std::abs(mirror / E2 - 1) < 0.015);
}
