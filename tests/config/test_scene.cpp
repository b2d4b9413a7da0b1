#include <doctest/doctest.h>

#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"

using namespace lpm;

namespace {
const std::string kMinimal = R"({
  // comments are allowed
  "lattice": {"radius": 0.5},
  "materials": {"Al": {"E": 70e9, "nu": 0.33}},
  "laminate": {"plies": [{"material": "Al", "thickness": 2}]},
  "specimen": {"length": 4, "width": 2},
  "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x", "y", "z"]},
               {"name": "right", "region": {"face": "x+", "layers": 2}, "displacement": {"x": 1e-3}}]
})";

std::string error_of(const std::string& text) {
  try {
    config::parse_scene(text, "case.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto p = text.find(from);
  REQUIRE(p != std::string::npos);
  return text.replace(p, from.size(), to);
}
}  // namespace

TEST_CASE("a minimal scene parses with the documented defaults") {
  const auto s = config::parse_scene(kMinimal, "dir/minimal.json");
  CHECK(s.units == config::Units::SI);
  CHECK(s.title == "minimal");
  CHECK(s.increments == 1);
  CHECK(s.solver.tolerance == 1e-6);
  CHECK(s.output.directory == std::filesystem::path("out/minimal"));
  CHECK(s.materials[0].isotropic_input);
  CHECK(s.materials[0].constants.G12 == doctest::Approx(70e9 / 2.66));
  CHECK(s.materials[0].closure == material::Closure::tensor);
  CHECK(s.groups[1].prescription[0] == config::Prescription::displacement);
  CHECK(s.groups[1].region.layers == 2);
  CHECK(s.groups[0].prescription[2] == config::Prescription::displacement);
  CHECK_FALSE(s.failure.enabled);
  const auto mm = config::parse_scene(
      with(kMinimal, R"("lattice")", R"("units": "mm-N-MPa", "lattice")"), "x.json");
  CHECK(mm.units == config::Units::mm_N_MPa);
}

TEST_CASE("errors name the JSON path and what was expected") {
  CHECK(error_of(with(kMinimal, R"("radius": 0.5)", R"("radius": -1)"))
            .find("lattice.radius: expected a positive number, got -1") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("radius": 0.5)", R"("radius": "big")"))
            .find("lattice.radius: expected a number, got the string \"big\"") !=
        std::string::npos);
  CHECK(error_of(with(kMinimal, R"("nu": 0.33)", R"("nu": 0.33, "nuu": 1)"))
            .find("materials.Al.nuu: unknown key") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("face": "x-")", R"("face": "x-", "layer": 2)"))
            .find("boundary[0].region.layer: unknown key") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("material": "Al")", R"("material": "Steel")"))
            .find("laminate.plies[0].material: expected the name of a material defined in "
                  "\"materials\" (\"Al\")") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("face": "x-")", R"("face": "left")"))
            .find("boundary[0].region.face: expected one of \"x-\"") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("fix": ["x", "y", "z"])", R"("fix": ["x", "x"])"))
            .find("component x is given twice") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("specimen")", R"("loading": {"increments": 0}, "specimen")"))
            .find("loading.increments: expected an integer in [1,") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("specimen")", R"("solver": {"tolerance": -1}, "specimen")"))
            .find("solver.tolerance: expected a positive number") != std::string::npos);
  // A cascade tolerance tighter than the tolerance itself would end cascades looser than a step.
  CHECK(error_of(with(kMinimal, R"("specimen")",
                      R"("solver": {"tolerance": 1e-6, "cascade_tolerance": 1e-7}, "specimen")"))
            .find("solver.cascade_tolerance: expected a relative tolerance in [solver.tolerance, "
                  "1)") != std::string::npos);
  CHECK(
      error_of(with(kMinimal, R"("specimen")", R"("solver": {"cascade_tolerance": 1}, "specimen")"))
          .find("solver.cascade_tolerance") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("name": "right")", R"("name": "left")"))
            .find("boundary[1].name") != std::string::npos);
  CHECK(error_of(with(kMinimal, R"("E": 70e9, "nu": 0.33)", R"("E": 70e9, "nu": 0.33, "E1": 3)"))
            .find("not both") != std::string::npos);
}

TEST_CASE("malformed JSON reports line and column") {
  const std::string bad = "{\n  \"lattice\": {\"radius\": 0.5},\n  \"materials\": {\"Al\" {}}\n}";
  const auto msg = error_of(bad);
  CHECK(msg.find("case.json:3:") != std::string::npos);
  CHECK(msg.find("malformed JSON") != std::string::npos);
}

TEST_CASE("a missing config file is an input error naming the file") {
  try {
    config::load_scene("/nonexistent/scene.json");
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("/nonexistent/scene.json") != std::string::npos);
  }
}
