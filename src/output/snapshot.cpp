#include "lpm/output/snapshot.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "lpm/core/error.hpp"
#include "lpm/core/reduce.hpp"
#include "lpm/failure/failure.hpp"
#include "lpm/forces/forces.hpp"

namespace lpm::output {

namespace {
bool wants(const std::vector<std::string>& fields, const char* name) {
  return std::find(fields.begin(), fields.end(), name) != fields.end();
}
constexpr const char* kFamilyArrays[failure::kNumDamageGroups] = {
    "damage_fibre", "damage_matrix", "damage_shear", "damage_interface"};
}  // namespace

std::vector<double> current_positions(const ModelParts& model,
                                      std::span<const double> displacement) {
  const auto& x = model.particles.position;
  if (displacement.size() != x.size())
    throw std::invalid_argument("current_positions: displacement has " +
                                std::to_string(displacement.size()) + " values, expected " +
                                std::to_string(x.size()));
  std::vector<double> p(x.size());
  const auto m = static_cast<std::ptrdiff_t>(x.size());
#pragma omp parallel for schedule(static) if (m > 3 * core::kParallelMinParticles)
  for (std::ptrdiff_t k = 0; k < m; ++k) p[k] = x[k] + displacement[k];
  return p;
}

std::vector<double> damage(const ModelParts& model) {
  const auto& bonds = model.bonds;
  const auto n = static_cast<std::ptrdiff_t>(model.particles.size());
  std::vector<double> d(model.particles.size(), 0.0);
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const std::uint32_t begin = bonds.row_begin[i], end = bonds.row_begin[i + 1];
    std::uint32_t broken = 0;
    for (std::uint32_t b = begin; b < end; ++b)
      broken += bonds.state[b] != bonds::kIntact ? 1u : 0u;
    if (end > begin) d[i] = static_cast<double>(broken) / static_cast<double>(end - begin);
  }
  return d;
}

std::vector<double> damage_by_family(const ModelParts& model) {
  const auto& bonds = model.bonds;
  const std::size_t np = model.particles.size();
  const auto n = static_cast<std::ptrdiff_t>(np);
  std::vector<double> d(failure::kNumDamageGroups * np, 0.0);
  const auto& angles = model.ply_angles;
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    std::uint32_t total[failure::kNumDamageGroups] = {}, broken[failure::kNumDamageGroups] = {};
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b) {
      const auto g =
          static_cast<int>(failure::damage_group(bonds, model.particles.ply.data(), angles, i, b));
      ++total[g];
      broken[g] += bonds.state[b] != bonds::kIntact ? 1u : 0u;
    }
    for (int g = 0; g < failure::kNumDamageGroups; ++g)
      if (total[g] > 0)
        d[static_cast<std::size_t>(g) * np + i] =
            static_cast<double>(broken[g]) / static_cast<double>(total[g]);
  }
  return d;
}

std::vector<std::int32_t> broken_bond_lines(const ModelParts& model) {
  const auto& bonds = model.bonds;
  std::vector<std::int32_t> lines;
  for (std::size_t i = 0; i < model.particles.size(); ++i)
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
      if (bonds.state[b] != bonds::kIntact && static_cast<std::size_t>(bonds.neighbour[b]) > i) {
        lines.push_back(static_cast<std::int32_t>(i));
        lines.push_back(bonds.neighbour[b]);
      }
  return lines;
}

std::vector<double> stress_vtk_order(const ModelParts& model, std::span<const double> displacement,
                                     const double* shell_sums) {
  const std::size_t np = model.particles.size();
  if (displacement.size() != 3 * np)
    throw std::invalid_argument("stress_vtk_order: displacement has " +
                                std::to_string(displacement.size()) + " values, expected " +
                                std::to_string(3 * np));
  const auto& view = model.view;
  std::vector<double> own_sums;
  if (shell_sums == nullptr) {
    own_sums.resize(forces::kShellSumStride * np);
    forces::compute_shell_sums(view, displacement.data(), own_sums.data());
    shell_sums = own_sums.data();
  }
  std::vector<double> s(6 * np);
  forces::virial_stress(view, displacement.data(), shell_sums, model.particle_volume, s.data());
  // forces::virial_stress gives Voigt order (xx, yy, zz, yz, xz, xy); VTK wants xx, yy, zz, xy, yz,
  // xz.
  const auto n = static_cast<std::ptrdiff_t>(np);
#pragma omp parallel for schedule(static) if (n > core::kParallelMinParticles)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    double* t = s.data() + 6 * i;
    const double yz = t[3], xz = t[4], xy = t[5];
    t[3] = xy;
    t[4] = yz;
    t[5] = xz;
  }
  return s;
}

std::vector<std::string> snapshot_array_names(const std::vector<std::string>& fields) {
  std::vector<std::string> names;
  // A fixed order, whatever the order in the config (so files are comparable).
  if (wants(fields, "displacement")) names.emplace_back("displacement");
  if (wants(fields, "damage")) names.emplace_back("damage");
  if (wants(fields, "damage_by_family"))
    for (const char* a : kFamilyArrays) names.emplace_back(a);
  if (wants(fields, "ply")) names.emplace_back("ply");
  if (wants(fields, "stress")) names.emplace_back("stress");
  return names;
}

SnapshotStats write_snapshot(const std::filesystem::path& path, const ModelParts& model,
                             std::span<const double> displacement, double time,
                             const config::OutputSpec& output, const double* shell_sums) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t np = model.particles.size();
  const auto& fields = output.fields;
  const auto points = current_positions(model, displacement);
  VtkSnapshot snap;
  // The owned particles come first in the store (and are all of it in a single-process run);
  // every array below is per stored particle, so writing num_owned points writes their values.
  snap.points = std::span<const double>(points).first(3 * model.particles.num_owned);
  snap.time = time;
  std::vector<double> dmg, family, stress;
  std::vector<std::int32_t> lines;
  if (wants(fields, "displacement"))
    snap.point_data.push_back(
        {"displacement", 3, VtkPointArray::Type::Float64, displacement.data()});
  if (wants(fields, "damage")) {
    dmg = damage(model);
    snap.point_data.push_back({"damage", 1, VtkPointArray::Type::Float64, dmg.data()});
  }
  if (wants(fields, "damage_by_family")) {
    family = damage_by_family(model);
    for (int g = 0; g < failure::kNumDamageGroups; ++g)
      snap.point_data.push_back({kFamilyArrays[g], 1, VtkPointArray::Type::Float64,
                                 family.data() + static_cast<std::size_t>(g) * np});
  }
  if (wants(fields, "ply"))
    snap.point_data.push_back({"ply", 1, VtkPointArray::Type::UInt8, model.particles.ply.data()});
  if (wants(fields, "stress")) {
    stress = stress_vtk_order(model, displacement, shell_sums);
    snap.point_data.push_back({"stress", 6, VtkPointArray::Type::Float64, stress.data()});
  }
  if (output.broken_bond_lines) {
    lines = broken_bond_lines(model);
    snap.lines = lines;
  }
  write_vtu(path, snap);
  SnapshotStats stats;
  for (auto array : snap.point_data) {
    array.data = nullptr;
    stats.arrays.push_back(std::move(array));
  }
  std::error_code ec;
  stats.bytes = std::filesystem::file_size(path, ec);
  if (ec) stats.bytes = 0;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

std::string snapshot_file_name(int increment) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "snapshot_%06d.vtu", increment);
  return buf;
}

std::string partitioned_snapshot_file_name(int increment) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "snapshot_%06d.pvtu", increment);
  return buf;
}

std::string snapshot_piece_file_name(int increment, int rank) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "snapshot_%06d_p%04d.vtu", increment, rank);
  return buf;
}

}  // namespace lpm::output
