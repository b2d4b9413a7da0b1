#pragma once
// Small scenes for tests, built from JSON text so the tests exercise the real parser.
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "lpm/app/model.hpp"
#include "lpm/config/scene.hpp"

namespace lpm::test {

inline const char* kIM7 =
    R"("IM7": { "E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290,
  "G23": 3500, "nu12": 0.32, "nu13": 0.32, "nu23": 0.30 })";

/// A block nx × ny × nz (spacing 1, R = 0.5) with the given plies (each `layers` thick) and
/// boundary JSON.
inline std::string block_scene(int nx, int ny, const std::string& plies_json,
                               const std::string& boundary_json,
                               const std::string& materials_json = std::string("{") + kIM7 + "}",
                               const std::string& extra = "") {
  return std::string("{ \"units\": \"mm-N-MPa\", \"lattice\": {\"radius\": 0.5}, \"materials\": ") +
         materials_json + ", \"laminate\": {\"plies\": " + plies_json +
         "}, \"specimen\": {\"length\": " + std::to_string(nx) +
         ", \"width\": " + std::to_string(ny) + "}, \"boundary\": " + boundary_json + extra + "}";
}

inline app::Model model_from(const std::string& json) {
  return app::build_model(config::parse_scene(json, "test.json"));
}

/// A monitor-only boundary (nothing prescribed) for tests that only evaluate forces.
inline const char* kMonitor =
    R"([{"name": "all", "region": {"box": [[-1e9,-1e9,-1e9],[1e9,1e9,1e9]]}}])";

/// The same scene with lattice.surface_correction set to `value` (JSON text: true, false,
/// "\"mirror\"", ...; the scene must say {"radius": 0.5}).
inline std::string with_face_rule(std::string scene, const std::string& value) {
  const std::string key = R"("lattice": {"radius": 0.5})";
  const auto at = scene.find(key);
  if (at == std::string::npos) throw std::logic_error("with_face_rule: no lattice key");
  scene.replace(at, key.size(),
                std::string(R"("lattice": {"radius": 0.5, "surface_correction": )") + value + "}");
  return scene;
}

/// The same scene with lattice.surface_correction = true ("twin") or false ("off").
inline std::string with_surface_correction(std::string scene, bool on = true) {
  return with_face_rule(std::move(scene), on ? "true" : "false");
}

/// A 9 × 8 × 4 [0/90] IM7 block (2 layers per ply) with a central hole of radius 2.1, monitor
/// boundary only: the forces, tangent and stiffness tests' awkward geometry.
inline std::string holed_cross_ply_scene() {
  std::string scene = block_scene(
      9, 8,
      R"([{"material": "IM7", "angle": 0, "thickness": 2}, {"material": "IM7", "angle": 90, "thickness": 2}])",
      kMonitor);
  const std::string key = R"("width": 8)";
  scene.replace(
      scene.find(key), key.size(),
      R"("width": 8, "cutouts": [{"type": "hole", "center": [4.5, 4.0], "radius": 2.1}])");
  return scene;
}

// A notched [0/90] IM7 coupon (4 x 1.6 mm, R = 0.1: 640 particles) pulled along x by `pull` mm
// in `increments` increments; with 0.012 mm in 5, bonds start to break in increment 4. `rest` is
// the scene after "loading" (e.g. a "solver" block, "failure", "output"), without the final brace.
inline std::string notched_cross_ply(const std::string& pull, int increments,
                                     const std::string& rest, const std::string& e2 = "9080") {
  return R"({
  "title": "notched cross-ply coupon",
  "units": "mm-N-MPa",
  "lattice": {"radius": 0.1},
  "materials": {"IM7": {"E1": 171420, "E2": )" +
         e2 + R"(, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
                        "nu12": 0.32, "nu13": 0.32, "nu23": 0.30,
                        "failure": {"criterion": "strength", "Xt": 2326, "Yt": 62.3, "S12": 92.3}}},
  "laminate": {"plies": [{"material": "IM7", "angle": 0, "thickness": 0.4},
                         {"material": "IM7", "angle": 90, "thickness": 0.4}]},
  "specimen": {"length": 4, "width": 1.6, "cutouts": [{"type": "notch", "from": [2.0, 0], "to": [2.0, 0.6]}]},
  "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
               {"name": "right", "region": {"face": "x+"}, "displacement": {"x": )" +
         pull + R"(}}],
  "loading": {"increments": )" +
         std::to_string(increments) + "},\n" + rest + "\n}";
}

inline std::vector<double> random_field(std::size_t n, double amplitude, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dist(-amplitude, amplitude);
  std::vector<double> v(n);
  for (auto& x : v) x = dist(rng);
  return v;
}

}  // namespace lpm::test
