// libFuzzer target: the config loader and validator must turn every input into either a scene
// and a model, or an lpm::InputError. Anything else -- another exception type, a crash, a
// sanitizer report, a hang -- is a bug. Built and run by tools/fuzz (not part of ctest).
//
// Besides libFuzzer's byte-level mutations, a structure-aware mutator edits inputs that parse as
// JSON at the level of the document (values replaced by edge cases, keys dropped, misspelt or
// duplicated, array elements repeated, types swapped), so that mutants get past the parser and
// exercise the validator and the model builder.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "lpm/app/model.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"
#include "lpm/failure/criterion.hpp"
#include "lpm/lattice/lattice.hpp"

namespace {

// Scenes with more sites than this are not built (each run must stay fast) ...
constexpr double kMaxBuiltSites = 20000;
// ... unless they are so large that build_model must refuse them before allocating anything:
// its own limit is 2^31/32 ~ 6.7e7 sites, and 1e9 sites would need ~650 GB.
constexpr double kMustRefuseSites = 1e9;

using nlohmann::json;

void collect(json& node, std::vector<json*>& nodes, int depth, bool& too_deep) {
  if (depth > 64) {
    too_deep = true;
    return;
  }
  nodes.push_back(&node);
  if (node.is_object() || node.is_array())
    for (auto& child : node) collect(child, nodes, depth + 1, too_deep);
}

const char* const kWords[] = {"title",
                              "units",
                              "SI",
                              "mm-N-MPa",
                              "lattice",
                              "radius",
                              "materials",
                              "E1",
                              "E2",
                              "E3",
                              "G12",
                              "G13",
                              "G23",
                              "nu12",
                              "nu13",
                              "nu23",
                              "E",
                              "nu",
                              "closure",
                              "tensor",
                              "cyclic",
                              "failure",
                              "criterion",
                              "strength",
                              "energy",
                              "stretch",
                              "Xt",
                              "Yt",
                              "Zt",
                              "S12",
                              "S13",
                              "S23",
                              "G1c",
                              "G2c",
                              "fibre",
                              "transverse",
                              "shear",
                              "laminate",
                              "plies",
                              "material",
                              "angle",
                              "thickness",
                              "interface",
                              "specimen",
                              "length",
                              "width",
                              "cutouts",
                              "type",
                              "hole",
                              "notch",
                              "center",
                              "from",
                              "to",
                              "boundary",
                              "name",
                              "region",
                              "face",
                              "x-",
                              "x+",
                              "y-",
                              "y+",
                              "z-",
                              "z+",
                              "layers",
                              "box",
                              "fix",
                              "x",
                              "y",
                              "z",
                              "displacement",
                              "force",
                              "loading",
                              "increments",
                              "solver",
                              "method",
                              "adr",
                              "tolerance",
                              "max_iterations",
                              "enabled",
                              "batch_fraction",
                              "max_rebalances",
                              "min_increment_fraction",
                              "stop_at_load_fraction",
                              "scatter",
                              "seed",
                              "output",
                              "directory",
                              "vtk_every",
                              "checkpoint_every",
                              "fields",
                              "damage",
                              "damage_by_family",
                              "ply",
                              "stress",
                              "broken_bonds",
                              "traction",
                              "distribution",
                              "profile",
                              "uniform",
                              "sinusoidal_x",
                              "sinusoidal_y",
                              "bisinusoidal",
                              "span",
                              "origin",
                              "profiles",
                              "line",
                              "plane",
                              "normal",
                              "at",
                              "axis",
                              "newton-pcg",
                              "overshoot",
                              "cleave",
                              "IM7",
                              "",
                              "left"};

json edge_number(std::mt19937& rng, double x) {
  switch (rng() % 16) {
    case 0:
      return 0;
    case 1:
      return -x;
    case 2:
      return 2 * x;
    case 3:
      return x / 2;
    case 4:
      return x + 1;
    case 5:
      return std::nextafter(x, 2 * x + 1);
    case 6:
      return 1e-9;
    case 7:
      return 1e9;
    case 8:
      return 1e308;
    case 9:
      return 5e-324;
    case 10:
      return -0.0;
    case 11:
      return std::round(x);
    case 12:
      return 45;
    case 13:
      return static_cast<std::int64_t>(rng() % 1000) - 10;
    case 14:
      return std::uint64_t{18446744073709551615u};
    default:
      return x * (1.0 + 1e-7);
  }
}

json random_scalar(std::mt19937& rng) {
  switch (rng() % 6) {
    case 0:
      return nullptr;
    case 1:
      return rng() % 2 == 0;
    case 2:
      return kWords[rng() % std::size(kWords)];
    case 3:
      return json::array();
    case 4:
      return json::object();
    default:
      return edge_number(rng, 0.125);
  }
}

std::string misspell(std::mt19937& rng, std::string key) {
  if (key.empty()) return "x";
  const std::size_t i = rng() % key.size();
  switch (rng() % 3) {
    case 0:
      return key.insert(i, 1, key[i]);
    case 1:
      return key.erase(i, 1);
    default:
      return key + "s";
  }
}

void mutate(json& doc, std::mt19937& rng) {
  std::vector<json*> nodes;
  bool too_deep = false;
  collect(doc, nodes, 0, too_deep);
  json& node = *nodes[rng() % nodes.size()];
  if (rng() % 8 == 0) {
    node = random_scalar(rng);
  } else if (node.is_number()) {
    node = edge_number(rng, node.get<double>());
  } else if (node.is_string()) {
    node = rng() % 4 == 0 ? misspell(rng, node.get<std::string>())
                          : std::string(kWords[rng() % std::size(kWords)]);
  } else if (node.is_object()) {
    const auto n = node.size();
    const std::string word = kWords[rng() % std::size(kWords)];
    if (n == 0 || rng() % 3 == 0) {
      node[word] = rng() % 2                                  ? random_scalar(rng)
                   : nodes[rng() % nodes.size()]->is_object() ? json::object()
                                                              : json(1);
      return;
    }
    auto it = node.begin();
    std::advance(it, static_cast<std::ptrdiff_t>(rng() % n));
    const std::string key = it.key();
    switch (rng() % 3) {
      case 0:
        node.erase(key);
        break;  // drop a key
      case 1: {
        json v = *it;
        node.erase(key);
        node[misspell(rng, key)] = std::move(v);
        break;
      }  // misspell it
      default: {
        json v = *it;
        node[word] = std::move(v);
        break;
      }  // move the value under another key
    }
  } else if (node.is_array()) {
    const auto n = node.size();
    if (n == 0) {
      node.push_back(random_scalar(rng));
      return;
    }
    const std::size_t i = rng() % n;
    switch (rng() % 3) {
      case 0:
        node.erase(i);
        break;
      case 1: {
        json copy = node[i];
        node.push_back(std::move(copy));
        break;
      }
      default: {
        json copy = node[i];
        node.insert(node.begin(), std::move(copy));
        break;
      }
    }
  } else {
    node = random_scalar(rng);
  }
}

}  // namespace

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                               std::size_t max_size, unsigned int seed) {
  std::mt19937 rng(seed);
  if (rng() % 3 == 0) return LLVMFuzzerMutate(data, size, max_size);
  json doc =
      json::parse(data, data + size, nullptr, /*allow_exceptions=*/false, /*ignore_comments=*/true);
  if (doc.is_discarded()) return LLVMFuzzerMutate(data, size, max_size);
  {
    std::vector<json*> nodes;
    bool too_deep = false;
    collect(doc, nodes, 0, too_deep);
    if (too_deep) return LLVMFuzzerMutate(data, size, max_size);
  }
  const int rounds = 1 + static_cast<int>(rng() % 3);
  for (int r = 0; r < rounds; ++r) mutate(doc, rng);
  // (A misspelling may split a UTF-8 sequence: replace rather than throw; raw mutations still
  // feed the parser invalid UTF-8.)
  const std::string text = doc.dump(rng() % 2 ? 1 : -1, ' ', false, json::error_handler_t::replace);
  if (text.size() > max_size) return LLVMFuzzerMutate(data, size, max_size);
  std::memcpy(data, text.data(), text.size());
  return text.size();
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const lpm::config::Scene scene = lpm::config::parse_scene(text, "fuzz.json");
    // build_model parses the failure criteria (failure/criterion.hpp); parse them here as well so
    // that scenes too large to build still feed that parser.
    for (const auto& m : scene.materials)
      (void)lpm::failure::parse_criterion(m.failure, lpm::failure::CriterionSite::ply);
    (void)lpm::failure::parse_criterion(scene.interface_failure,
                                        lpm::failure::CriterionSite::interface);
    // The same grid build_model starts from (make_grid does its own range checks).
    std::vector<lpm::lattice::PlyLayers> layers;
    std::vector<std::string> warnings;
    std::vector<double> ply_thickness;
    for (const auto& ply : scene.plies) ply_thickness.push_back(ply.thickness);
    const lpm::lattice::Grid grid = lpm::lattice::make_grid(scene.radius, scene.length, scene.width,
                                                            ply_thickness, layers, warnings);
    const double sites = static_cast<double>(grid.nx) * grid.ny * grid.nz;
    if (sites > kMaxBuiltSites && sites <= kMustRefuseSites) return 0;
    const lpm::app::Model model = lpm::app::build_model(scene);
    if (sites > kMustRefuseSites) {
      std::fprintf(stderr, "build_model accepted a scene of %g sites\n", sites);
      std::abort();
    }
    (void)lpm::app::describe_model(model);
  } catch (const lpm::InputError&) {
    // The expected outcome for bad input.
  }
  return 0;
}
