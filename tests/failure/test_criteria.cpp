// Failure criteria one by one (failure/criterion.hpp, failure/criteria/): for each criterion its
// strict parse (required keys, defaults, unknown keys, the message naming the JSON path) and its
// critical stretches per bond family and for interface bonds, against the formulas of
// docs/config.md "Failure criteria" evaluated here from the material data.
#include <doctest/doctest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "lpm/app/model.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"
#include "lpm/failure/criterion.hpp"
#include "lpm/material/orthotropic.hpp"
#include "lpm/material/spring_constants.hpp"

namespace {

using lpm::failure::CriterionSite;
using lpm::material::Family;
using nlohmann::json;

lpm::failure::PlyProperties ply(double radius, double E3 = 9080) {
  lpm::failure::PlyProperties p;
  p.constants = {171420, 9080, E3, 5290, 5290, 3500, 0.32, 0.32, 0.30};
  p.springs = lpm::material::spring_constants(lpm::material::stiffness_matrix(p.constants), radius,
                                              lpm::material::Closure::tensor);
  return p;
}

lpm::failure::Criterion parse(const json& block, CriterionSite site,
                              const std::string& path = "materials.m.failure") {
  const auto c = lpm::failure::parse_criterion({block, path}, site);
  REQUIRE(c.has_value());
  return *c;
}

std::string parse_error(const json& block, CriterionSite site) {
  try {
    (void)lpm::failure::parse_criterion({block, "materials.m.failure"}, site);
  } catch (const lpm::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

double ply_stretch(const lpm::failure::Criterion& c, const lpm::failure::PlyProperties& p,
                   Family f) {
  return lpm::failure::ply_stretch(c, p, f, 0.125);
}

// The energy calibration of docs/theory.md §9 for a crack plane cutting one axial bond of k_a and
// four diagonals of each of k_d, k_e.
double energy_stretch(double G, double k_a, double k_d, double k_e) {
  return std::sqrt(4.0 * G / (k_a + 4 * k_d + 4 * k_e));
}

}  // namespace

TEST_CASE("criteria: the names, in the variant's order, and an absent block is no criterion") {
  CHECK(lpm::failure::criterion_names() ==
        std::vector<std::string>{"strength", "energy", "stretch"});
  CHECK_FALSE(lpm::failure::parse_criterion({}, CriterionSite::ply).has_value());
  CHECK_FALSE(lpm::failure::parse_criterion({}, CriterionSite::interface).has_value());
}

TEST_CASE("criteria: an unknown or missing criterion, an unknown key, a bad value name the path") {
  CHECK(parse_error({{"criterion", "tsai-wu"}}, CriterionSite::ply) ==
        "materials.m.failure.criterion: expected one of \"strength\", \"energy\", \"stretch\", got "
        "the string \"tsai-wu\"");
  CHECK(parse_error({{"Xt", 1}}, CriterionSite::ply) ==
        "materials.m.failure.criterion: expected \"strength\", \"energy\" or \"stretch\", got "
        "nothing (the key is missing)");
  CHECK(parse_error({{"criterion", "energy"}, {"G1c", 0.2}, {"G3c", 1}}, CriterionSite::ply)
            .starts_with("materials.m.failure.G3c: unknown key"));
  CHECK(parse_error({{"criterion", "energy"}, {"G1c", 0}}, CriterionSite::ply) ==
        "materials.m.failure.G1c: expected a positive number, got 0");
  // The interface strength takes Zt and S13 only: a ply key there is unknown.
  CHECK(parse_error({{"criterion", "strength"}, {"Zt", 60}, {"S13", 90}, {"Xt", 1}},
                    CriterionSite::interface)
            .starts_with("materials.m.failure.Xt: unknown key"));
  CHECK(parse_error({{"criterion", "stretch"}, {"fibre", 0.02}, {"transverse", 0.01}},
                    CriterionSite::ply) ==
        "materials.m.failure.shear: expected a positive number, got nothing (the key is missing)");
}

TEST_CASE("criteria: strength, parse (defaults) and critical stretches") {
  const auto p = ply(0.125);
  const auto& e = p.constants;
  SUBCASE("ply, with the defaults Zt = Yt, S13 = S23 = S12") {
    const auto c = parse({{"criterion", "strength"}, {"Xt", 2326}, {"Yt", 62.3}, {"S12", 92.3}},
                         CriterionSite::ply);
    REQUIRE(std::holds_alternative<lpm::failure::StrengthCriterion>(c));
    CHECK(ply_stretch(c, p, Family::a1) == 2326 / e.E1);
    CHECK(ply_stretch(c, p, Family::a2) == 62.3 / e.E2);
    CHECK(ply_stretch(c, p, Family::a3) == 62.3 / e.E3);
    CHECK(ply_stretch(c, p, Family::d12) == 92.3 / (2 * e.G12));
    CHECK(ply_stretch(c, p, Family::d13) == 92.3 / (2 * e.G13));
    CHECK(ply_stretch(c, p, Family::d23) == 92.3 / (2 * e.G23));
  }
  SUBCASE("ply, every strength given") {
    const auto c = parse({{"criterion", "strength"},
                          {"Xt", 2326},
                          {"Yt", 62.3},
                          {"S12", 92.3},
                          {"Zt", 50},
                          {"S13", 80},
                          {"S23", 70}},
                         CriterionSite::ply);
    CHECK(ply_stretch(c, p, Family::a3) == 50 / e.E3);
    CHECK(ply_stretch(c, p, Family::d13) == 80 / (2 * e.G13));
    CHECK(ply_stretch(c, p, Family::d23) == 70 / (2 * e.G23));
  }
  SUBCASE("interface: Zt over the mean E3, S13 over twice the mean out-of-plane shear modulus") {
    const auto c =
        parse({{"criterion", "strength"}, {"Zt", 60}, {"S13", 90}}, CriterionSite::interface);
    const auto q = ply(0.125, 12000);
    CHECK(lpm::failure::interface_stretch(c, p, q, true, 0.125) == 60 / (0.5 * (9080 + 12000)));
    CHECK(lpm::failure::interface_stretch(c, p, q, false, 0.125) ==
          doctest::Approx(90 / (2 * (5290 + 3500) / 2.0)).epsilon(1e-14));
    // Interface keys are required there, the ply's are not read.
    CHECK(parse_error({{"criterion", "strength"}, {"Zt", 60}}, CriterionSite::interface) ==
          "materials.m.failure.S13: expected a positive number, got nothing (the key is missing)");
  }
}

TEST_CASE("criteria: energy, parse (G2c defaults to G1c) and critical stretches") {
  const double R = 0.125;
  const auto p = ply(R);
  const auto& k = p.springs.k;  // k1, k3, k5, k7, k11, k15
  const auto c = parse({{"criterion", "energy"}, {"G1c", 0.21}, {"G2c", 0.84}}, CriterionSite::ply);
  REQUIRE(std::holds_alternative<lpm::failure::EnergyCriterion>(c));
  // Mode I on the plane normal to each axis; diagonals: the weaker of their two planes, mode II.
  CHECK(ply_stretch(c, p, Family::a1) == energy_stretch(0.21, k[0], k[3], k[4]));
  CHECK(ply_stretch(c, p, Family::a2) == energy_stretch(0.21, k[1], k[3], k[5]));
  CHECK(ply_stretch(c, p, Family::a3) == energy_stretch(0.21, k[2], k[4], k[5]));
  CHECK(ply_stretch(c, p, Family::d12) ==
        std::min(energy_stretch(0.84, k[0], k[3], k[4]), energy_stretch(0.84, k[1], k[3], k[5])));
  CHECK(ply_stretch(c, p, Family::d23) ==
        std::min(energy_stretch(0.84, k[1], k[3], k[5]), energy_stretch(0.84, k[2], k[4], k[5])));
  // s_c ∝ R^(-1/2) through the spring constants: a quarter of the radius doubles it.
  CHECK(ply_stretch(c, ply(R / 4), Family::a2) ==
        doctest::Approx(2 * ply_stretch(c, p, Family::a2)).epsilon(1e-12));
  // The default G2c = G1c: diagonals then use the mode I toughness.
  const auto one = parse({{"criterion", "energy"}, {"G1c", 0.21}}, CriterionSite::ply);
  CHECK(ply_stretch(one, p, Family::d13) ==
        std::min(energy_stretch(0.21, k[0], k[3], k[4]), energy_stretch(0.21, k[2], k[4], k[5])));
  // Interface: the plane normal to z, the mean of the two plies; normal bonds mode I.
  const auto q = ply(R, 12000);
  const auto& kq = q.springs.k;
  const auto itf =
      parse({{"criterion", "energy"}, {"G1c", 0.21}, {"G2c", 0.84}}, CriterionSite::interface);
  CHECK(lpm::failure::interface_stretch(itf, p, q, true, R) ==
        0.5 * (energy_stretch(0.21, k[2], k[4], k[5]) + energy_stretch(0.21, kq[2], kq[4], kq[5])));
  CHECK(lpm::failure::interface_stretch(itf, p, q, false, R) ==
        0.5 * (energy_stretch(0.84, k[2], k[4], k[5]) + energy_stretch(0.84, kq[2], kq[4], kq[5])));
}

TEST_CASE("criteria: stretch, parse (interface shear defaults to transverse) and stretches") {
  const auto p = ply(0.125);
  const auto c =
      parse({{"criterion", "stretch"}, {"fibre", 0.02}, {"transverse", 0.005}, {"shear", 0.01}},
            CriterionSite::ply);
  REQUIRE(std::holds_alternative<lpm::failure::StretchCriterion>(c));
  CHECK(ply_stretch(c, p, Family::a1) == 0.02);
  CHECK(ply_stretch(c, p, Family::a2) == 0.005);
  CHECK(ply_stretch(c, p, Family::a3) == 0.005);
  for (Family f : {Family::d12, Family::d13, Family::d23}) CHECK(ply_stretch(c, p, f) == 0.01);
  const auto itf =
      parse({{"criterion", "stretch"}, {"transverse", 0.004}}, CriterionSite::interface);
  CHECK(lpm::failure::interface_stretch(itf, p, p, true, 0.125) == 0.004);
  CHECK(lpm::failure::interface_stretch(itf, p, p, false, 0.125) == 0.004);
  const auto both = parse({{"criterion", "stretch"}, {"transverse", 0.004}, {"shear", 0.006}},
                          CriterionSite::interface);
  CHECK(lpm::failure::interface_stretch(both, p, p, false, 0.125) == 0.006);
  // "fibre" belongs to the ply form only.
  CHECK(parse_error({{"criterion", "stretch"}, {"transverse", 0.004}, {"fibre", 0.02}},
                    CriterionSite::interface)
            .starts_with("materials.m.failure.fibre: unknown key"));
}

TEST_CASE("criteria: the scene keeps the blocks, build_model parses them (message with the path)") {
  json scene = {
      {"units", "mm-N-MPa"},
      {"lattice", {{"radius", 0.125}}},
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
          {"nu23", 0.30},
          {"failure", {{"criterion", "strength"}, {"Xt", 2326}, {"Yt", 62.3}, {"S12", 92.3}}}}}}},
      {"laminate",
       {{"plies", json::array({{{"material", "m"}, {"thickness", 0.5}},
                               {{"material", "m"}, {"thickness", 0.5}}})},
        {"interface", {{"failure", {{"criterion", "stretch"}, {"transverse", 0.004}}}}}}},
      {"specimen", {{"length", 2.0}, {"width", 1.0}}},
      {"boundary",
       json::array({{{"name", "left"}, {"region", {{"face", "x-"}}}, {"fix", {"x", "y", "z"}}}})}};
  const auto s = lpm::config::parse_scene(scene.dump(), "criteria.json");
  CHECK(s.materials[0].failure.given());
  CHECK(s.materials[0].failure.path == "materials.m.failure");
  CHECK(s.interface_failure.path == "laminate.interface.failure");
  const auto model = lpm::app::build_model(s);
  REQUIRE(model.material_criteria.size() == 1);
  CHECK(std::holds_alternative<lpm::failure::StrengthCriterion>(*model.material_criteria[0]));
  CHECK(std::holds_alternative<lpm::failure::StretchCriterion>(*model.interface_criterion));
  // A bad block passes the config parser (it only checks for an object) and is refused, naming
  // its path, before any geometry is built.
  scene["materials"]["m"]["failure"]["Xt"] = -1;
  const auto bad = lpm::config::parse_scene(scene.dump(), "criteria.json");
  CHECK_THROWS_WITH_AS(lpm::app::build_model(bad),
                       "materials.m.failure.Xt: expected a positive number, got -1",
                       lpm::InputError);
  scene["materials"]["m"]["failure"] = 3;
  CHECK_THROWS_WITH_AS(lpm::config::parse_scene(scene.dump(), "criteria.json"),
                       "criteria.json: materials.m.failure: expected an object, got 3",
                       lpm::InputError);
}
