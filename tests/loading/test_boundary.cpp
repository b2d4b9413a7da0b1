// Boundary groups: distributed loads (force totals spread by a profile, tractions per cell face)
// and the strictness of their input.
#include <doctest/doctest.h>

#include <cmath>
#include <numeric>

#include "../support/scenes.hpp"
#include "lpm/core/error.hpp"
#include "lpm/loading/boundary.hpp"

using namespace lpm;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A 12 x 8 x 4 block (spacing 1, R = 0.5) of one 0° ply, fixed at the bottom, with `top` as the
// loaded group's JSON (its region is the top layer unless the text says otherwise).
std::string scene_with(const std::string& group) {
  return test::block_scene(
      12, 8, R"([{"material": "IM7", "angle": 0, "thickness": 4}])",
      R"([{"name": "base", "region": {"face": "z-"}, "fix": ["x", "y", "z"]}, )" + group + "]");
}

std::string error_of(const std::string& json) {
  try {
    test::model_from(json);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

struct Loaded {
  app::Model model;
  const loading::Group* group;
  double total(int axis) const {
    double sum = 0;
    for (auto p : group->members)
      sum += model.boundary.applied_force[3 * static_cast<std::size_t>(p) + axis];
    return sum;
  }
};

Loaded loaded(const std::string& group) {
  Loaded l{test::model_from(scene_with(group)), nullptr};
  l.group = &l.model.boundary.groups.at(1);
  return l;
}

}  // namespace

TEST_CASE(
    "a force total with a bisinusoidal distribution sums to the total and follows the profile") {
  // Span and origin put the sines' zeros on the first and last columns (x, y = 0.5 and 11.5 / 7.5).
  const auto l = loaded(R"({"name": "top", "region": {"face": "z+"}, "force": {"z": -3.0},
      "distribution": {"profile": "bisinusoidal", "span": [11, 7], "origin": [0.5, 0.5]}})");
  REQUIRE(l.group->members.size() == 96);
  CHECK(l.total(2) == doctest::Approx(-3.0).epsilon(1e-13));
  CHECK(l.total(0) == 0.0);
  CHECK(l.group->value[2] == -3.0);
  CHECK(l.group->distributed[2]);
  CHECK_FALSE(l.group->distributed[0]);
  // Each share is total × profile / Σ profile.
  double sum = 0;
  for (auto p : l.group->members) {
    const double x = l.model.particles.position[3 * p], y = l.model.particles.position[3 * p + 1];
    sum += std::sin(kPi * (x - 0.5) / 11) * std::sin(kPi * (y - 0.5) / 7);
  }
  for (auto p : l.group->members) {
    const double x = l.model.particles.position[3 * p], y = l.model.particles.position[3 * p + 1];
    const double expected =
        -3.0 * std::sin(kPi * (x - 0.5) / 11) * std::sin(kPi * (y - 0.5) / 7) / sum;
    CHECK(l.model.boundary.applied_force[3 * p + 2] == doctest::Approx(expected).epsilon(1e-12));
    if (x == 0.5 || y == 7.5) CHECK(std::abs(l.model.boundary.applied_force[3 * p + 2]) < 1e-15);
  }
  // The centre columns carry the most.
  double fmax = 0;
  std::int32_t pmax = -1;
  for (auto p : l.group->members)
    if (-l.model.boundary.applied_force[3 * p + 2] > fmax) {
      fmax = -l.model.boundary.applied_force[3 * p + 2];
      pmax = p;
    }
  CHECK(l.model.particles.position[3 * pmax] == 6.5);
  CHECK(std::abs(l.model.particles.position[3 * pmax + 1] - 4.0) == 0.5);  // y = 3.5 and 4.5 tie
}

TEST_CASE(
    "a traction gives each member traction × profile × (2R)², and the group's total is their sum") {
  SUBCASE("sinusoidal_x on the top face") {
    const auto l = loaded(R"({"name": "top", "region": {"face": "z+"}, "traction": {"z": -2.0},
        "distribution": {"profile": "sinusoidal_x", "span": [11], "origin": [0.5, 0]}})");
    double expected_total = 0;
    for (auto p : l.group->members) {
      const double x = l.model.particles.position[3 * p];
      const double f = -2.0 * std::sin(kPi * (x - 0.5) / 11) * 1.0;  // (2R)² = 1
      CHECK(l.model.boundary.applied_force[3 * p + 2] == doctest::Approx(f).epsilon(1e-14));
      expected_total += f;
    }
    CHECK(l.total(2) == doctest::Approx(expected_total).epsilon(1e-14));
    CHECK(l.group->value[2] == doctest::Approx(expected_total).epsilon(1e-14));
    // The discrete sum approaches q0 · (2a/π) · width for the half sine over the span.
    CHECK(l.group->value[2] == doctest::Approx(-2.0 * 2 * 11 / kPi * 8).epsilon(0.01));
  }
  SUBCASE("sinusoidal_y, a shear traction on a box one layer thick") {
    const auto l = loaded(
        R"({"name": "top", "region": {"box": [[0, 0, 3], [12, 8, 4]]}, "traction": {"x": 0.5},
        "distribution": {"profile": "sinusoidal_y", "span": [8]}})");
    REQUIRE(l.group->members.size() == 96);
    for (auto p : l.group->members) {
      const double y = l.model.particles.position[3 * p + 1];
      CHECK(l.model.boundary.applied_force[3 * p] ==
            doctest::Approx(0.5 * std::sin(kPi * y / 8)).epsilon(1e-14));
    }
    CHECK(l.group->distributed[0]);
  }
  SUBCASE("uniform: every member gets traction × (2R)² and the radius enters squared") {
    auto json = scene_with(R"({"name": "top", "region": {"face": "z+"}, "traction": {"z": -1.5}})");
    json.replace(json.find("\"radius\": 0.5"), 13, "\"radius\": 0.25");
    json.replace(json.find("\"length\": 12"), 12, "\"length\": 6");
    json.replace(json.find("\"width\": 8"), 10, "\"width\": 4");
    json.replace(json.find("\"thickness\": 4"), 14, "\"thickness\": 2");
    const auto m = test::model_from(json);
    const auto& g = m.boundary.groups.at(1);
    REQUIRE(g.members.size() == 96);
    for (auto p : g.members)
      CHECK(m.boundary.applied_force[3 * p + 2] == doctest::Approx(-1.5 * 0.25));
    CHECK(g.value[2] == doctest::Approx(-1.5 * 6 * 4));  // the face area times the traction
    CHECK_FALSE(g.distributed[2]);
  }
}

TEST_CASE("an evenly spread force is unchanged: total / members on each") {
  const auto l =
      loaded(R"({"name": "top", "region": {"face": "z+"}, "force": {"z": -9.6, "x": 1.0}})");
  for (auto p : l.group->members) {
    CHECK(l.model.boundary.applied_force[3 * p + 2] == -9.6 / 96);
    CHECK(l.model.boundary.applied_force[3 * p] == 1.0 / 96);
  }
  CHECK_FALSE(l.group->distributed[2]);
  // "distribution": {"profile": "uniform"} is the same thing.
  const auto u = loaded(R"({"name": "top", "region": {"face": "z+"}, "force": {"z": -9.6},
      "distribution": {"profile": "uniform"}})");
  for (auto p : u.group->members) CHECK(u.model.boundary.applied_force[3 * p + 2] == -9.6 / 96);
}

TEST_CASE("distributed loads: strict input with clear messages") {
  const auto top = std::string(R"({"name": "top", "region": {"face": "z+"}, )");
  CHECK(
      error_of(
          scene_with(
              top +
              R"("traction": {"z": -1}, "distribution": {"profile": "bisinusoidal", "span": [11]}})"))
          .find("boundary[1].distribution.span: expected an array of 2 positive numbers [a, b]") !=
      std::string::npos);
  CHECK(
      error_of(
          scene_with(
              top +
              R"("traction": {"z": -1}, "distribution": {"profile": "sinusoidal_x", "span": [11, 7]}})"))
          .find("distribution.span: expected an array of 1 positive number") != std::string::npos);
  CHECK(
      error_of(
          scene_with(
              top +
              R"("traction": {"z": -1}, "distribution": {"profile": "sinusoidal_x", "span": [-1]}})"))
          .find("distribution.span: expected an array of 1 positive number") != std::string::npos);
  CHECK(
      error_of(scene_with(top +
                          R"("traction": {"z": -1}, "distribution": {"profile": "sinusoidal_x"}})"))
          .find("distribution.span: expected an array of 1 positive number (the half-wavelength), "
                "got nothing") != std::string::npos);
  CHECK(error_of(
            scene_with(top + R"("traction": {"z": -1}, "distribution": {"profile": "parabolic"}})"))
            .find("distribution.profile: expected one of \"uniform\", \"sinusoidal_x\"") !=
        std::string::npos);
  CHECK(error_of(scene_with(top + R"("traction": {"z": -1}, "distribution": {"span": [1]}})"))
            .find("distribution.profile: expected one of") != std::string::npos);
  CHECK(error_of(
            scene_with(
                top +
                R"("traction": {"z": -1}, "distribution": {"profile": "uniform", "span": [1]}})"))
            .find("the uniform profile takes no \"span\"") != std::string::npos);
  CHECK(
      error_of(
          scene_with(
              top +
              R"("traction": {"z": -1}, "distribution": {"profile": "sinusoidal_x", "span": [4], "orign": [0, 0]}})"))
          .find("distribution.orign: unknown key") != std::string::npos);
  CHECK(error_of(
            scene_with(
                top + R"("fix": ["z"], "distribution": {"profile": "sinusoidal_x", "span": [4]}})"))
            .find("\"distribution\" shapes a \"force\" or \"traction\", but this group prescribes "
                  "neither") != std::string::npos);
  CHECK(error_of(scene_with(top + R"("force": {"z": -1}, "traction": {"z": -1}})"))
            .find("component z is given twice") != std::string::npos);
  CHECK(error_of(scene_with(top + R"("traction": {}})"))
            .find("boundary[1].traction: expected an object with at least one of") !=
        std::string::npos);
  // A force total cannot follow a profile that sums to <= 0 over the group (here: x - x0 = -6 ..
  // 5).
  CHECK(
      error_of(
          scene_with(
              top +
              R"("force": {"z": -1}, "distribution": {"profile": "sinusoidal_x", "span": [11], "origin": [6.5, 0]}})"))
          .find("boundary[1] (group \"top\").distribution: the sinusoidal_x profile sums to") !=
      std::string::npos);
  // A traction acts on a surface: one lattice layer.
  CHECK(error_of(
            scene_with(
                R"({"name": "top", "region": {"face": "z+", "layers": 2}, "traction": {"z": -1}})"))
            .find("boundary[1] (group \"top\").traction: a traction acts on a surface; give the "
                  "face region \"layers\": 1") != std::string::npos);
  CHECK(
      error_of(
          scene_with(
              R"({"name": "top", "region": {"box": [[0, 0, 2], [12, 8, 4]]}, "traction": {"z": -1}})"))
          .find("the box selects particles in more than one lattice plane") != std::string::npos);
  // Prescribing a force on a fixed DOF stays an error, whatever its profile value.
  CHECK(error_of(test::block_scene(12, 8, R"([{"material": "IM7", "angle": 0, "thickness": 4}])",
                                   R"([{"name": "edge", "region": {"face": "x-"}, "fix": ["z"]},
                                       {"name": "top", "region": {"face": "z+"}, "traction": {"z": -1},
                                        "distribution": {"profile": "sinusoidal_x", "span": [11], "origin": [0.5, 0]}}])"))
            .find("is already prescribed by group \"edge\"") != std::string::npos);
}
