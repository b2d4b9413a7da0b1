#include "lpm/app/model.hpp"

#include "lpm/core/memory.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "lpm/core/error.hpp"

namespace lpm::app {

std::size_t estimate_memory_bytes(std::size_t sites) {
  // Per particle: site (12) + position (24) + ply (1) + boundary (3 + 48) + solver state
  // (u, u_prev, v, f, r, r_prev, mass: 7 × 24) + shell sums (32); per bond end (18 per particle):
  // neighbour (4) + direction (1) + state (1) + critical stretch (8) + the default free-face
  // rule's slot and mate slot (8; the twin rule needs 1, none 0). Plus ~20 % for set-up.
  const double per_particle = 12 + 24 + 1 + 51 + 7 * 24 + 32 + 18 * (4 + 1 + 1 + 8 + 8);
  return static_cast<std::size_t>(1.2 * per_particle * static_cast<double>(sites));
}

std::size_t available_memory_bytes() {
  return core::available_memory_bytes();
}

namespace {

void check_cutouts(const config::Scene& scene, const lattice::Grid& grid) {
  const double L = scene.length, W = scene.width, tol = 1e-9 * std::max(L, W);
  for (std::size_t i = 0; i < scene.cutouts.size(); ++i) {
    const auto& c = scene.cutouts[i];
    const std::string where = "specimen.cutouts[" + std::to_string(i) + "]";
    auto inside = [&](const std::array<double, 2>& p) {
      return p[0] >= -tol && p[0] <= L + tol && p[1] >= -tol && p[1] <= W + tol;
    };
    if (c.kind == config::CutoutSpec::Kind::hole) {
      if (!inside(c.center))
        throw InputError(
            where + ".center: the hole centre lies outside the specimen [0, length] × [0, width]");
      if (c.radius >= 0.5 * std::min(L, W) &&
          (c.center[0] - c.radius < 0 || c.center[0] + c.radius > L) &&
          (c.center[1] - c.radius < 0 || c.center[1] + c.radius > W))
        throw InputError(where + ".radius: the hole would cut the specimen apart");
      for (std::size_t k = 0; k < i; ++k) {
        const auto& o = scene.cutouts[k];
        if (o.kind != config::CutoutSpec::Kind::hole) continue;
        if (std::hypot(o.center[0] - c.center[0], o.center[1] - c.center[1]) < o.radius + c.radius)
          throw InputError(where + ": the hole overlaps specimen.cutouts[" + std::to_string(k) +
                           "]; merge them into one cut-out");
      }
    } else if (c.kind == config::CutoutSpec::Kind::notch) {
      if (!inside(c.from)) throw InputError(where + ".from: the notch starts outside the specimen");
      if (!inside(c.to)) throw InputError(where + ".to: the notch ends outside the specimen");
      const double thickness = scene.thickness(), ztol = 1e-9 * thickness;
      if (c.z_limited && (c.z_range[0] < -ztol || c.z_range[1] > thickness + ztol)) {
        std::ostringstream msg;
        msg << where << ".z: expected a range inside the laminate [0, " << thickness
            << "] (the thickness), got [" << c.z_range[0] << ", " << c.z_range[1] << "]";
        throw InputError(msg.str());
      }
    } else {
      if (!inside(c.from) || !inside(c.to))
        throw InputError(where +
                         ": the delamination rectangle from-to must lie on the specimen [0, "
                         "length] x [0, width]");
      // The plane must lie between two particle layers, or it would cut no bond cleanly.
      const double h = grid.spacing(), thickness = scene.thickness();
      const double layers = c.z / h;
      if (!(c.z < thickness - 0.5 * h) || std::abs(layers - std::round(layers)) > 1e-6) {
        std::ostringstream msg;
        msg << where
            << ".z: expected a plane between two particle layers inside the laminate, i.e. a whole "
               "multiple of the "
            << "particle spacing 2R = " << h << " strictly between 0 and the thickness "
            << thickness << " (e.g. a ply interface), got " << c.z;
        throw InputError(msg.str());
      }
    }
  }
}

}  // namespace

Model build_model(const config::Scene& scene, const ModelPart* part) {
  Model model;
  model.scene = scene;
  // The failure criteria first, as when the config parser read them: the scene keeps their blocks.
  for (const auto& mat : scene.materials)
    model.material_criteria.push_back(
        failure::parse_criterion(mat.failure, failure::CriterionSite::ply));
  model.interface_criterion =
      failure::parse_criterion(scene.interface_failure, failure::CriterionSite::interface);
  std::vector<lattice::PlyLayers> layers;
  std::vector<double> ply_thickness;
  for (const auto& ply : scene.plies) ply_thickness.push_back(ply.thickness);
  model.grid = lattice::make_grid(scene.radius, scene.length, scene.width, ply_thickness, layers,
                                  model.warnings);
  check_cutouts(scene, model.grid);

  // The whole lattice must fit in this process, or (a distributed run) this process's part of it.
  auto check_size = [](std::size_t sites) {
    const std::size_t need = estimate_memory_bytes(sites), have = available_memory_bytes();
    if (have > 0 && need > have) {
      std::ostringstream msg;
      msg << "lattice.radius: the scene needs about " << need / (1 << 20) << " MiB for " << sites
          << " particles but only " << have / (1 << 20)
          << " MiB are available; use a larger radius or a smaller specimen";
      throw InputError(msg.str());
    }
    if (sites > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 32)) {
      throw InputError(
          "lattice.radius: the scene would have " + std::to_string(sites) +
          " particles, more than the 67 million one process supports (bond indices are 32-bit)");
    }
  };
  if (!part) check_size(static_cast<std::size_t>(model.grid.nx) * model.grid.ny * model.grid.nz);

  // Per-ply material: C, spring constants, stability (docs/theory.md §3–4).
  std::vector<material::SpringConstants> springs;
  std::vector<double> angles;
  for (std::size_t p = 0; p < scene.plies.size(); ++p) {
    const auto& ply = scene.plies[p];
    const auto& mat = scene.materials[ply.material];
    const std::string where = "materials.\"" + mat.name + "\"";
    PlyInfo info;
    info.material = ply.material;
    info.angle = ply.angle;
    info.layers = layers[p];
    if (!bonds::angle_supported(ply.angle)) {
      std::ostringstream msg;
      msg << "laminate.plies[" << p << "].angle = " << ply.angle
          << ": only 0° and 90° plies are supported so far (their rotated lattices coincide with "
             "the "
             "global one, docs/theory.md §6)";
      throw InputError(msg.str());
    }
    info.C = material::stiffness_matrix(mat.constants, where);
    info.springs = material::spring_constants(info.C, scene.radius, mat.closure);
    if (auto why = material::stability_violation(info.springs, mat.constants); !why.empty()) {
      throw InputError(where + " (used by laminate.plies[" + std::to_string(p) + "]): " + why);
    }
    springs.push_back(info.springs);
    angles.push_back(ply.angle);
    model.plies.push_back(info);
  }

  if (part) {
    model.particles = part->particles(model.grid, layers);
    check_size(model.particles.size());
  } else {
    model.particles = lattice::fill_specimen(model.grid, layers, scene.cutouts);
  }
  if (model.particles.size() == 0)
    throw InputError("specimen.cutouts: the cut-outs remove every particle");
  model.bonds = bonds::build_bonds(model.grid, model.particles, scene.cutouts);
  model.constants = bonds::make_bond_constants(scene.radius, springs, angles);
  model.boundary = part ? part->boundary(model.grid, model.particles)
                        : loading::make_boundary(scene.groups, model.grid, model.particles);
  if (scene.surface_correction != config::FaceRule::off) {
    std::vector<std::uint8_t> prescribed_axes(model.particles.size(), 0);
    for (std::size_t i = 0; i < model.particles.size(); ++i)
      for (int a = 0; a < 3; ++a)
        if (model.boundary.dof_kind[3 * i + a] == loading::kPrescribed)
          prescribed_axes[i] |= static_cast<std::uint8_t>(1 << a);
    if (scene.surface_correction == config::FaceRule::twin)
      bonds::apply_surface_correction(model.bonds, model.grid, model.particles, prescribed_axes);
    else
      bonds::apply_mirror_correction(model.bonds, model.grid, model.particles, prescribed_axes);
  }
  if (scene.contact) {
    // Per ply and global axis: penalty · 2R · E_axis (a 90° ply has E1 along y).
    std::vector<double> axis_stiffness;
    for (const auto& ply : model.plies) {
      const auto& e = scene.materials[static_cast<std::size_t>(ply.material)].constants;
      const bool turned = std::abs(std::remainder(ply.angle, 180.0)) > 45.0;
      for (const double E : {turned ? e.E2 : e.E1, turned ? e.E1 : e.E2, e.E3})
        axis_stiffness.push_back(scene.contact_penalty * model.grid.spacing() * E);
    }
    const auto& g = model.grid;
    std::vector<std::int32_t> site_index(static_cast<std::size_t>(g.nx) *
                                             static_cast<std::size_t>(g.ny) *
                                             static_cast<std::size_t>(g.nz),
                                         -1);
    const auto& site = model.particles.site;
    for (std::size_t i = 0; i < model.particles.size(); ++i)
      site_index[static_cast<std::size_t>(site[3 * i]) +
                 static_cast<std::size_t>(g.nx) *
                     (static_cast<std::size_t>(site[3 * i + 1]) +
                      static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(site[3 * i + 2]))] =
          static_cast<std::int32_t>(i);
    model.contact =
        forces::build_contact(model.particles.size(), site.data(), g.nx, g.ny, g.nz, site_index,
                              model.bonds.row_begin.data(), model.bonds.direction.data(),
                              std::move(axis_stiffness), g.spacing());
  }
  for (std::size_t k = 0; k < scene.failure.no_fail.size(); ++k) {
    // A bond's critical stretch reads both of its ends, which may be a ghost of a distributed
    // part: the zone's ghosts count too (in one process there are none).
    const auto members =
        loading::select_region_stored(scene.failure.no_fail[k], model.grid, model.particles);
    if (!part) check_no_fail_members(k, static_cast<std::int64_t>(members.size()));
    model.no_fail.resize(model.particles.size(), 0);
    for (const auto i : members) model.no_fail[static_cast<std::size_t>(i)] = 1;
  }
  if (model.boundary.num_prescribed == 0) {
    model.warnings.push_back(
        "no displacement is prescribed anywhere: rigid-body motion is restrained only by "
        "the applied forces being balanced; relaxation may drift");
  }
  return model;
}

std::string describe_model(const Model& m) {
  std::ostringstream out;
  const auto& s = m.scene;
  out << "scene      " << s.title << "  (" << s.source.string() << ", units "
      << config::units_name(s.units) << ")\n";
  out << "lattice    R = " << m.grid.radius << ", spacing " << m.grid.spacing() << ", " << m.grid.nx
      << " x " << m.grid.ny << " x " << m.grid.nz << " sites\n";
  out << "particles  " << m.particles.size() << "\n";
  out << "bonds      " << bonds::count_pairs(m.bonds) << " (" << m.bonds.num_bond_ends()
      << " bond ends)" << (m.constants.nonlocal ? "" : "; every T = 0: nonlocal pass skipped")
      << "\n";
  if (!m.bonds.weight.empty()) {
    std::size_t doubled = 0;
    for (auto w : m.bonds.weight) doubled += (w & 1);
    out << "surface    correction \"twin\": " << doubled
        << " bond ends stand in for their missing collinear twin\n";
  }
  if (!m.bonds.ghosts.empty())
    out << "surface    correction \"mirror\": " << m.bonds.ghosts.num_slots()
        << " bond ends stand in for missing bonds (mean of the opposite and the mirror bond)\n";
  out << "memory     about " << std::fixed << std::setprecision(1)
      << static_cast<double>(estimate_memory_bytes(m.particles.size())) / (1 << 20) << " MiB\n"
      << std::defaultfloat;
  if (!m.contact.empty())
    out << "contact    " << m.contact.partner.size() / 2
        << " cut-out pairs + broken axial bonds, compression-only, penalty "
        << m.scene.contact_penalty << " (forces/contact.hpp)\n";
  out << "plies      " << m.plies.size() << " (bottom to top)\n";
  out << std::setprecision(5);
  for (std::size_t p = 0; p < m.plies.size(); ++p) {
    const auto& ply = m.plies[p];
    const auto& mat = s.materials[ply.material];
    out << "  ply " << p << ": " << mat.name << " at " << ply.angle << " deg, layers "
        << ply.layers.first_layer << ".." << ply.layers.first_layer + ply.layers.num_layers - 1
        << ", closure " << (mat.closure == material::Closure::tensor ? "tensor" : "cyclic") << "\n";
    static constexpr const char* k_names[] = {"k1", "k3", "k5", "k7", "k11", "k15"};
    static constexpr const char* T_names[] = {"T1", "T3", "T5", "T7", "T11", "T15"};
    out << "    ";
    for (int f = 0; f < 6; ++f)
      out << k_names[f] << " = " << ply.springs.k[f] << (f < 5 ? ", " : "\n");
    out << "    ";
    for (int f = 0; f < 6; ++f)
      out << T_names[f] << " = " << ply.springs.T[f] << (f < 5 ? ", " : "\n");
    out << "    stability margin min(k1,k3,k5)/max = " << material::stability_margin(ply.springs)
        << "\n";
  }
  out << "boundary   " << m.boundary.groups.size() << " group(s)\n";
  static constexpr const char* axis[] = {"x", "y", "z"};
  for (const auto& g : m.boundary.groups) {
    out << "  " << g.name << ": " << g.members.size() << " particles;";
    bool any = false;
    for (int a = 0; a < 3; ++a) {
      if (g.prescription[a] == config::Prescription::none) continue;
      any = true;
      out << " " << axis[a]
          << (g.prescription[a] == config::Prescription::displacement ? " displacement "
                                                                      : " force ")
          << g.value[a];
    }
    if (!any) out << " monitor";
    out << "\n";
  }
  out << "loading    " << s.increments << " increment(s); solver "
      << config::solver_method_name(s.solver.method) << ", tolerance " << s.solver.tolerance
      << ", max " << s.solver.max_iterations << " iterations\n";
  out << "output     " << s.output.directory.string() << "\n";
  for (const auto& w : m.warnings) out << "warning: " << w << "\n";
  return out.str();
}

void check_no_fail_members(std::size_t k, std::int64_t members) {
  if (members == 0)
    throw InputError("failure.no_fail[" + std::to_string(k) +
                     "]: selects no particle; check the face/layers or the box corners against "
                     "the specimen (particles sit at (i + 1/2)·2R)");
}

failure::FailureInputs failure_inputs(const Model& model) {
  failure::FailureInputs in;
  for (const auto& ply : model.plies) {
    const auto material = static_cast<std::size_t>(ply.material);
    in.plies.push_back({ply.angle,
                        {model.scene.materials[material].constants, ply.springs},
                        model.material_criteria[material],
                        model.scene.materials[material].name});
  }
  in.interface = model.interface_criterion;
  in.radius = model.grid.radius;
  in.scatter = model.scene.failure.scatter;
  in.seed = model.scene.failure.seed;
  in.global_index = model.global_index.empty() ? nullptr : model.global_index.data();
  return in;
}

std::vector<double> critical_stretches(const Model& model) {
  return failure::critical_stretches(model.bonds, model.particles.ply, model.no_fail,
                                     failure_inputs(model));
}

std::vector<double> ply_angles(const Model& model) {
  std::vector<double> angles;
  for (const auto& ply : model.plies) angles.push_back(ply.angle);
  return angles;
}

output::ModelParts model_parts(const Model& model) {
  return {model.grid,   model.particles,         model.bonds,      model.constants, model.boundary,
          model.view(), model.particle_volume(), ply_angles(model)};
}

}  // namespace lpm::app
