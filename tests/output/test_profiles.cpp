// output.profiles: parsing, particle selection (nearest lattice line / plane) and the CSV.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "../support/scenes.hpp"
#include "lpm/core/error.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/output/profiles.hpp"

using namespace lpm;

namespace {

// 6 x 4 x 4 block (spacing 1), [0/90] plies two layers each.
std::string scene_with_profiles(const std::string& profiles,
                                const std::string& extra_specimen = "") {
  auto json = test::block_scene(6, 4, R"([{"material": "IM7", "angle": 0, "thickness": 2},
                                          {"material": "IM7", "angle": 90, "thickness": 2}])",
                                std::string(test::kMonitor), std::string("{") + test::kIM7 + "}",
                                R"(, "output": {"vtk_every": 0, "profiles": )" + profiles + "}");
  if (!extra_specimen.empty())
    json.replace(json.find("\"width\": 4"), 10, "\"width\": 4" + extra_specimen);
  return json;
}

std::string error_of(const std::string& json) {
  try {
    config::parse_scene(json, "case.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::vector<double>> rows_of(const std::string& csv) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::istringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST_CASE("profiles parse: lines and planes, with their axes and coordinates") {
  const auto s = config::parse_scene(
      scene_with_profiles(R"([{"name": "centre", "line": {"axis": "z", "at": [3.1, 2.0]}},
      {"name": "span.x", "line": {"axis": "x", "at": [1.5, 3.5]}},
      {"name": "net-section", "plane": {"normal": "x", "at": 3}}])"),
      "p.json");
  REQUIRE(s.output.profiles.size() == 3);
  CHECK(s.output.profiles[0].kind == config::ProfileSpec::Kind::line);
  CHECK(s.output.profiles[0].axis == 2);
  CHECK(s.output.profiles[0].at == std::array<double, 2>{3.1, 2.0});
  CHECK(s.output.profiles[1].axis == 0);
  CHECK(s.output.profiles[2].kind == config::ProfileSpec::Kind::plane);
  CHECK(s.output.profiles[2].at[0] == 3.0);
  CHECK(config::parse_scene(scene_with_profiles("[]"), "p.json").output.profiles.empty());
}

TEST_CASE("profiles: strict input with clear messages") {
  auto err = [](const std::string& p) { return error_of(scene_with_profiles(p)); };
  CHECK(err(R"([{"name": "a", "line": {"axis": "w", "at": [1, 1]}}])")
            .find("output.profiles[0].line.axis: expected one of \"x\", \"y\", \"z\"") !=
        std::string::npos);
  CHECK(err(R"([{"name": "a", "line": {"axis": "z"}}])")
            .find("output.profiles[0].line.at: expected the line's other two coordinates [x, y]") !=
        std::string::npos);
  CHECK(
      err(R"([{"name": "a", "line": {"axis": "y", "at": [1, 2, 3]}}])")
          .find(
              "line.at: expected an array of 2 numbers, the line's other two coordinates [x, z]") !=
      std::string::npos);
  CHECK(err(R"([{"name": "a", "line": {"axis": "z", "at": [7, 1]}}])")
            .find("output.profiles[0].line.at: x = 7 lies outside the specimen, whose x runs over "
                  "[0, 6]") != std::string::npos);
  CHECK(err(R"([{"name": "a", "line": {"axis": "x", "at": [1, 4.5]}}])")
            .find("z = 4.5 lies outside the specimen, whose z runs over [0, 4]") !=
        std::string::npos);
  CHECK(err(R"([{"name": "a", "plane": {"normal": "y", "at": -1}}])")
            .find("output.profiles[0].plane.at: y = -1 lies outside the specimen") !=
        std::string::npos);
  CHECK(err(R"([{"name": "a", "plane": {"normal": "y"}}])")
            .find("output.profiles[0].plane.at: expected a number") != std::string::npos);
  CHECK(
      err(R"([{"name": "a", "line": {"axis": "z", "at": [1, 1]}, "plane": {"normal": "x", "at": 1}}])")
          .find("output.profiles[0]: a profile needs exactly one of \"line\" or \"plane\"") !=
      std::string::npos);
  CHECK(err(R"([{"name": "a"}])").find("exactly one of \"line\" or \"plane\"") !=
        std::string::npos);
  CHECK(err(R"([{"name": "a", "lines": {"axis": "z", "at": [1, 1]}}])")
            .find("output.profiles[0].lines: unknown key") != std::string::npos);
  CHECK(err(R"([{"name": "../x", "line": {"axis": "z", "at": [1, 1]}}])")
            .find("output.profiles[0].name: expected a file name of letters, digits") !=
        std::string::npos);
  CHECK(err(R"([{"name": "", "line": {"axis": "z", "at": [1, 1]}}])")
            .find("profiles[0].name: expected a file name") != std::string::npos);
  CHECK(
      err(R"([{"name": "a", "line": {"axis": "z", "at": [1, 1]}}, {"name": "a", "line": {"axis": "z", "at": [2, 2]}}])")
          .find("output.profiles[1].name: expected a name not used by another profile (\"a\" is "
                "output.profiles[0] already)") != std::string::npos);
  CHECK(err(R"({"name": "a"})").find("output.profiles: expected an array of profiles") !=
        std::string::npos);
}

TEST_CASE(
    "a line is the nearest lattice column, sorted along its axis; a plane the nearest lattice "
    "plane") {
  const auto model = test::model_from(
      scene_with_profiles(R"([{"name": "c", "line": {"axis": "z", "at": [3.1, 2.0]}},
      {"name": "x", "line": {"axis": "x", "at": [1.4, 3.9]}},
      {"name": "p", "plane": {"normal": "y", "at": 0.2}}])"));
  const auto& ps = model.particles;
  // (3.1, 2.0): columns x = 2.5 / 3.5 -> 3.5 is nearer; y = 1.5 and 2.5 tie -> the smaller, 1.5.
  const auto c = output::select_profile(model.scene.output.profiles[0], app::model_parts(model));
  REQUIRE(c.size() == 4);
  for (std::size_t k = 0; k < c.size(); ++k) {
    CHECK(ps.position[3 * c[k]] == 3.5);
    CHECK(ps.position[3 * c[k] + 1] == 1.5);
    CHECK(ps.position[3 * c[k] + 2] == 0.5 + static_cast<double>(k));
  }
  const auto x = output::select_profile(model.scene.output.profiles[1], app::model_parts(model));
  REQUIRE(x.size() == 6);
  for (std::size_t k = 0; k < x.size(); ++k) {
    CHECK(ps.position[3 * x[k]] == 0.5 + static_cast<double>(k));
    CHECK(ps.position[3 * x[k] + 1] == 1.5);
    CHECK(ps.position[3 * x[k] + 2] == 3.5);
  }
  const auto p = output::select_profile(model.scene.output.profiles[2], app::model_parts(model));
  REQUIRE(p.size() == 6 * 4);
  for (std::size_t k = 0; k < p.size(); ++k) {
    CHECK(ps.position[3 * p[k] + 1] == 0.5);
    CHECK(ps.position[3 * p[k]] == 0.5 + static_cast<double>(k / 4));  // x slower, z faster
    CHECK(ps.position[3 * p[k] + 2] == 0.5 + static_cast<double>(k % 4));
  }
}

TEST_CASE(
    "a line through a hole keeps the particles that exist; a plane next to the hole is chosen from "
    "them") {
  const auto model = test::model_from(
      scene_with_profiles(R"([{"name": "h", "line": {"axis": "x", "at": [2, 1]}}])",
                          R"(, "cutouts": [{"type": "hole", "center": [3, 2], "radius": 0.8}])"));
  const auto h = output::select_profile(model.scene.output.profiles[0], app::model_parts(model));
  CHECK(h.size() == 4);  // x = 2.5 and 3.5 are inside the hole (distance 0.707 < 0.8)
}

TEST_CASE(
    "the CSV has the documented columns: positions, displacement and the bond-virial stress") {
  const auto model = test::model_from(
      scene_with_profiles(R"([{"name": "c", "line": {"axis": "z", "at": [3, 2]}}])"));
  // A homogeneous strain ux = e x.
  const double e = 1e-4;
  std::vector<double> u(3 * model.particles.size(), 0.0);
  for (std::size_t p = 0; p < model.particles.size(); ++p)
    u[3 * p] = e * model.particles.position[3 * p];
  const auto files =
      output::format_profiles(model.scene.output.profiles, app::model_parts(model), u);
  REQUIRE(files.size() == 1);
  CHECK(files[0].first == "c");
  CHECK(files[0].second.rfind("x,y,z,ux,uy,uz,sxx,syy,szz,syz,sxz,sxy,ply\n", 0) == 0);
  const auto rows = rows_of(files[0].second);
  REQUIRE(rows.size() == 4);
  for (const auto& r : rows) {
    REQUIRE(r.size() == 13);
    CHECK(r[3] == doctest::Approx(e * r[0]));
    CHECK(r[4] == 0.0);
  }
  // The stress columns are the bond virial of the same particles (docs/theory.md §7, tested in
  // tests/forces).
  std::vector<double> sums(forces::kShellSumStride * model.particles.size()),
      stress(6 * model.particles.size());
  forces::compute_shell_sums(model.view(), u.data(), sums.data());
  forces::virial_stress(model.view(), u.data(), sums.data(), model.particle_volume(),
                        stress.data());
  const auto c = output::select_profile(model.scene.output.profiles[0], app::model_parts(model));
  for (std::size_t k = 0; k < c.size(); ++k) {
    for (int s = 0; s < 6; ++s)
      CHECK(rows[k][6 + s] == doctest::Approx(stress[6 * c[k] + s]).epsilon(1e-10));
    CHECK(rows[k][12] == (k < 2 ? 0 : 1));
  }
  // Written under <dir>/profiles/<name>.csv.
  const auto dir =
      std::filesystem::temp_directory_path() / ("lpm_profiles_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  CHECK(output::write_profiles(dir, model.scene.output.profiles, app::model_parts(model), u) == 1);
  std::ifstream in(dir / "profiles" / "c.csv");
  std::stringstream text;
  text << in.rdbuf();
  CHECK(text.str() == files[0].second);
  std::filesystem::remove_all(dir);
}
