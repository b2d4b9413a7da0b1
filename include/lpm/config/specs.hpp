#pragma once
// The parts of a scene (docs/config.md), plain types already validated for types and ranges:
// materials and their failure criteria, plies, cut-outs, regions, boundary groups, solver,
// failure and output settings. The layers above config read these parts without the whole
// scene (config/scene.hpp), which only the model assembly and the writers see.
#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "lpm/config/solver_method.hpp"
#include "lpm/material/orthotropic.hpp"
#include "lpm/material/spring_constants.hpp"

namespace lpm::config {

enum class Units { SI, mm_N_MPa };
const char* units_name(Units u);

/// A failure criterion block as written ({"criterion": ..., its keys}): how a ply's (or the
/// interface's) critical bond stretches are derived (docs/theory.md §9). The config layer only
/// checks that it is an object; failure::parse_criterion (failure/criterion.hpp) reads it strictly
/// while the model is built, so that the criteria live with their critical stretches.
struct CriterionBlock {
  nlohmann::json value;  // null: no criterion given
  std::string path;      // its JSON path, for messages (materials.IM7.failure)
  bool given() const { return !value.is_null(); }
};

struct MaterialSpec {
  std::string name;
  material::EngineeringConstants constants;
  bool isotropic_input = false;
  material::Closure closure = material::Closure::tensor;
  CriterionBlock failure;
};

struct PlySpec {
  int material = 0;  // index into Scene::materials
  double angle = 0;  // degrees about z
  double thickness = 0;
};

struct CutoutSpec {
  // hole: no particles inside the circle; notch: no bonds crossing the segment (through the
  // thickness, or only where the crossing point lies in z_range); delamination: no bonds crossing
  // the plane z inside the rectangle from–to.
  enum class Kind { hole, notch, delamination } kind = Kind::hole;
  std::array<double, 2> center{}, from{}, to{};
  double radius = 0;
  double z = 0;  // delamination plane
  // notch: when set, only bonds whose crossing point with the notch has z in [z_range[0],
  // z_range[1]] (edges included) are absent, e.g. a transverse crack through the 90° plies only.
  bool z_limited = false;
  std::array<double, 2> z_range{};
};

struct RegionSpec {
  enum class Kind { face, box } kind = Kind::face;
  int axis = 0;                      // face: 0,1,2 = x,y,z
  int side = 0;                      // face: 0 = minus, 1 = plus
  int layers = 1;                    // face: particle layers
  std::array<double, 3> lo{}, hi{};  // box
};

/// What a boundary group prescribes on each component.
enum class Prescription : std::uint8_t { none, displacement, force };

/// How a group's applied force is spread over its members: each member gets a share
/// proportional to the profile evaluated at its reference (x, y) (docs/config.md "distribution").
struct LoadDistribution {
  enum class Profile {
    uniform,
    sinusoidal_x,
    sinusoidal_y,
    bisinusoidal
  } profile = Profile::uniform;
  std::array<double, 2> span{};    // a (and b): half-wavelengths of the sines along x (and y)
  std::array<double, 2> origin{};  // (x0, y0): the profile is evaluated at (x - x0, y - y0)
  /// uniform: 1; sinusoidal_x: sin(pi (x-x0)/a); sinusoidal_y: sin(pi (y-y0)/b);
  /// bisinusoidal: sin(pi (x-x0)/a) sin(pi (y-y0)/b).
  double evaluate(double x, double y) const;
  bool is_uniform() const { return profile == Profile::uniform; }
};
const char* profile_name(LoadDistribution::Profile p);

struct GroupSpec {
  std::string name;
  RegionSpec region;
  std::array<Prescription, 3> prescription{Prescription::none, Prescription::none,
                                           Prescription::none};
  // displacement: the total displacement; force: the total force of the group; traction (a force
  // component given per area, see `traction`): the peak surface traction. Reached at the last
  // increment.
  std::array<double, 3> value{};
  std::array<bool, 3>
      traction{};  // force component given as a traction (force per area of the face)
  LoadDistribution distribution;  // shape of the force/traction components over the members
  bool is_monitor() const;
};

/// Couplings of the factored preconditioner: local springs only (one hop) or the whole material
/// stiffness (two hops).
enum class FactorStencil { local, tangent };

/// Local re-equilibration of failure rows (solver.local, docs/solvers.md).
struct LocalSpec {
  bool enabled = true;
  bool given = false;          // the scene has a solver.local object (a distributed run refuses it)
  int hops = 4;                // radius of the first region, in intact-bond hops
  int growths = 0;             // doublings of the radius while the residual test fails
  double max_fraction = 0.25;  // largest region, as a share of the particles
  double reduction = 0.05;     // relax each region until its residual fell by this factor
};

/// The cascade tolerance a scene gets when it sets none: two decades above the tolerance (where
/// the breaking paths measured the same as at the tolerance itself; docs/solvers.md), below 1.
constexpr double default_cascade_tolerance(double tolerance) {
  return 100 * tolerance < 1.0 ? 100 * tolerance : tolerance;
}

struct SolverSpec {
  SolverMethod method = SolverMethod::automatic;
  FactorStencil factor_stencil = FactorStencil::local;
  double tolerance = 1e-6;
  // Failure rows inside a cascade are relaxed to this (>= tolerance; docs/solvers.md, "Cascade
  // tolerance"); equal to the tolerance, every row is relaxed to it.
  double cascade_tolerance = default_cascade_tolerance(1e-6);
  std::int64_t max_iterations = 200000;
  LocalSpec local;
};

struct FailureControl {
  bool enabled = false;
  double batch_fraction = 1.0;  // break every bond within this fraction of the most critical
  int max_rebalances = 500;     // re-equilibrations per step before cutting it back
  double overshoot = 0.02;      // cut the step back if the first bond is over threshold by more
  bool cleave = true;           // a broken axial bond severs the diagonals crossing its crack face
  bool remove_mechanisms = true;  // particles whose intact bonds do not span 3-D lose them
  double min_increment_fraction = 1.0 / 64.0;  // smallest cut-back, as a fraction of one increment
  double stop_at_load_fraction = 0.0;  // stop once the load falls below this fraction of the peak
  double scatter = 0.0;                // coefficient of variation of critical stretches
  std::uint64_t seed = 1;
  // Regions whose bonds never break (grips/tabs): a bond with either end inside keeps holding.
  std::vector<RegionSpec> no_fail;
};

/// A set of particles whose displacement and stress are written as profiles/<name>.csv at the
/// end of a run: a lattice line (the column nearest to `at`, sorted along `axis`) or a lattice
/// plane (the plane normal to `axis` nearest to `at[0]`).
struct ProfileSpec {
  enum class Kind { line, plane } kind = Kind::line;
  std::string name;
  int axis = 2;                // line: its direction; plane: its normal (0,1,2 = x,y,z)
  std::array<double, 2> at{};  // line: the other two coordinates in x,y,z order; plane: at[0]
};

struct OutputSpec {
  std::filesystem::path directory;
  int vtk_every = 10;
  int checkpoint_every = 10;
  std::vector<std::string> fields{"displacement", "damage", "ply", "stress"};
  bool broken_bond_lines = false;
  std::vector<ProfileSpec> profiles;
};

}  // namespace lpm::config
