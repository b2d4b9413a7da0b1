#pragma once
// The scene: everything a config file describes (docs/config.md), already validated for types
// and ranges. Geometry-dependent checks (empty regions, cut-outs off the specimen) happen when
// the model is built. Its parts are the plain types of config/specs.hpp.
#include <filesystem>
#include <string>
#include <vector>

#include "lpm/config/specs.hpp"

namespace lpm::config {

enum class FaceRule { off, twin, mirror };

/// The config spelling of a rule ("off", "twin", "mirror").
const char* face_rule_name(FaceRule rule);

struct Scene {
  std::filesystem::path source;  // the config file
  std::string title;
  Units units = Units::SI;
  double radius = 0;
  // Free-face rule (lattice.surface_correction, docs/surface_correction.md): how a particle on a
  // free face (or a hole) makes up for its missing bonds. `off`: it does not (docs/theory.md
  // exactly); `twin`: a missing bond is replaced by its collinear opposite bond; `mirror`: by the
  // mean of that and of its mirror image across the face (right in stretching and in bending).
  FaceRule surface_correction = FaceRule::mirror;
  // Crack-face contact (forces/contact.hpp): a compression-only, frictionless normal spring between
  // axial neighbours with no intact bond (cut-out or broken), stiffness contact_penalty·2R·E_axis.
  bool contact = false;
  double contact_penalty = 1.0;
  std::vector<MaterialSpec> materials;
  std::vector<PlySpec> plies;
  CriterionBlock interface_failure;
  double length = 0, width = 0;
  std::vector<CutoutSpec> cutouts;
  std::vector<GroupSpec> groups;
  int increments = 1;
  SolverSpec solver;
  FailureControl failure;
  OutputSpec output;

  double thickness() const;
};

/// Parse and validate a config file. Throws InputError naming the file, the JSON path and what
/// was expected.
Scene load_scene(const std::filesystem::path& config_path);

/// Same, from text (`source_name` is used in messages and for the default output directory).
Scene parse_scene(const std::string& text, const std::filesystem::path& source_name);

}  // namespace lpm::config
