#pragma once
// The model built from a scene: lattice, plies, bonds, constants, boundary prescriptions.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "lpm/bonds/bond_table.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/lattice/lattice.hpp"
#include "lpm/loading/boundary.hpp"
#include "lpm/material/orthotropic.hpp"
#include "lpm/material/spring_constants.hpp"
#include "lpm/output/model_parts.hpp"

namespace lpm::app {

struct PlyInfo {
  int material = 0;
  double angle = 0;
  lattice::PlyLayers layers;
  material::Stiffness C;  // material frame
  material::SpringConstants springs;
};

struct Model {
  config::Scene scene;
  lattice::Grid grid;
  std::vector<PlyInfo> plies;
  lattice::ParticleStore particles;
  bonds::BondTable bonds;
  bonds::BondConstants constants;
  loading::Boundary boundary;
  std::vector<std::uint8_t>
      no_fail;  // per particle: 1 = inside a failure.no_fail region (or empty)
  std::vector<std::string> warnings;
  forces::ContactSet contact;  // crack-face contact pairs (empty unless scene.contact)
  // Failure criterion of each scene material (none if it gives none) and of the interface, read
  // from the scene's blocks (failure/criterion.hpp).
  std::vector<std::optional<failure::Criterion>> material_criteria;
  std::optional<failure::Criterion> interface_criterion;

  // A distributed run's part (ModelPart): the owned particles and the ghosts next to them, whose
  // shell sums the force pass computes (forces::LatticeView::num_with_shell_sums); 0 otherwise.
  std::size_t num_with_shell_sums = 0;
  // A distributed run's part: each stored particle's index in the whole lattice's order (the
  // failure scatter's key, the broken-bond count's tie-break); empty otherwise.
  std::vector<std::int64_t> global_index;

  double particle_volume() const { return 8.0 * grid.radius * grid.radius * grid.radius; }
  forces::LatticeView view() const {
    auto v = forces::make_view(bonds, particles.ply.data(), particles.num_owned, constants);
    if (!contact.empty()) v.contact = &contact;
    v.num_with_shell_sums = num_with_shell_sums;
    return v;
  }
};

/// Bytes the run will need for `sites` particles (upper bound used to refuse scenes that do not
/// fit).
std::size_t estimate_memory_bytes(std::size_t sites);

/// Available physical memory (MemAvailable), or 0 if unknown.
std::size_t available_memory_bytes();

/// One process's part of the specimen in a distributed run (app/distributed_run.hpp): its
/// particles (owned first, then the ghost margin) and their boundary prescriptions, in place of the
/// whole lattice's; build_model builds the bonds and the rest on them.
struct ModelPart {
  std::function<lattice::ParticleStore(const lattice::Grid&,
                                       const std::vector<lattice::PlyLayers>&)>
      particles;
  std::function<loading::Boundary(const lattice::Grid&, const lattice::ParticleStore&)> boundary;
};

/// Build and check the model (of the whole specimen, or of `part`). Throws InputError with the
/// offending config field. With `part`, a failure.no_fail region may select none of the part's
/// particles: the caller checks the regions over every process (check_no_fail_members).
Model build_model(const config::Scene& scene, const ModelPart* part = nullptr);

/// The InputError for failure.no_fail[k] when it selects `members` = 0 particles.
void check_no_fail_members(std::size_t k, std::int64_t members);

/// The model's failure data in the narrow form the failure layer takes (failure/failure.hpp).
failure::FailureInputs failure_inputs(const Model& model);
/// Critical stretch of every bond end of the model (failure::critical_stretches).
std::vector<double> critical_stretches(const Model& model);
/// Ply angle (degrees) per ply, for failure::damage_group.
std::vector<double> ply_angles(const Model& model);
/// The model's parts in the form the writers take (output/model_parts.hpp): references into
/// `model`, valid while it lives.
output::ModelParts model_parts(const Model& model);

/// Human-readable summary for --validate and the start of a run.
std::string describe_model(const Model& model);

}  // namespace lpm::app
