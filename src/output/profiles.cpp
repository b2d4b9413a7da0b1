#include "lpm/output/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "lpm/core/error.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/output/atomic_file.hpp"

namespace lpm::output {

std::vector<std::int32_t> select_profile(const config::ProfileSpec& spec, const ModelParts& model) {
  const auto& ps = model.particles;
  const std::size_t n = ps.num_owned;
  std::vector<std::int32_t> out;
  if (n == 0) return out;
  const auto& grid = model.grid;
  if (spec.kind == config::ProfileSpec::Kind::line) {
    const int a1 = spec.axis == 0 ? 1 : 0,
              a2 = spec.axis == 2 ? 1 : 2;  // the other two axes, in order
    // The existing column nearest to `at`: smallest distance, then smallest site indices.
    double best = std::numeric_limits<double>::infinity();
    std::int32_t bi = 0, bj = 0;
    for (std::size_t p = 0; p < n; ++p) {
      const std::int32_t i = ps.site[3 * p + a1], j = ps.site[3 * p + a2];
      const double d1 = grid.coordinate(i) - spec.at[0], d2 = grid.coordinate(j) - spec.at[1];
      const double d = d1 * d1 + d2 * d2;
      if (d < best || (d == best && (i < bi || (i == bi && j < bj)))) {
        best = d;
        bi = i;
        bj = j;
      }
    }
    for (std::size_t p = 0; p < n; ++p)
      if (ps.site[3 * p + a1] == bi && ps.site[3 * p + a2] == bj)
        out.push_back(static_cast<std::int32_t>(p));
    std::sort(out.begin(), out.end(), [&](std::int32_t x, std::int32_t y) {
      return ps.site[3 * static_cast<std::size_t>(x) + spec.axis] <
             ps.site[3 * static_cast<std::size_t>(y) + spec.axis];
    });
  } else {
    const int a = spec.axis, a1 = a == 0 ? 1 : 0, a2 = a == 2 ? 1 : 2;
    double best = std::numeric_limits<double>::infinity();
    std::int32_t bk = 0;
    for (std::size_t p = 0; p < n; ++p) {
      const std::int32_t k = ps.site[3 * p + a];
      const double d = std::abs(grid.coordinate(k) - spec.at[0]);
      if (d < best || (d == best && k < bk)) {
        best = d;
        bk = k;
      }
    }
    for (std::size_t p = 0; p < n; ++p)
      if (ps.site[3 * p + a] == bk) out.push_back(static_cast<std::int32_t>(p));
    std::sort(out.begin(), out.end(), [&](std::int32_t x, std::int32_t y) {
      const auto* sx = &ps.site[3 * static_cast<std::size_t>(x)];
      const auto* sy = &ps.site[3 * static_cast<std::size_t>(y)];
      return sx[a1] != sy[a1] ? sx[a1] < sy[a1] : sx[a2] < sy[a2];
    });
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> format_profiles(
    const std::vector<config::ProfileSpec>& specs, const ModelParts& model,
    const std::vector<double>& u) {
  std::vector<std::pair<std::string, std::string>> files;
  if (specs.empty()) return files;
  const auto& view = model.view;
  std::vector<double> sums(forces::kShellSumStride * model.particles.size(), 0.0);
  std::vector<double> stress(6 * model.particles.size(), 0.0);
  forces::compute_shell_sums(view, u.data(), sums.data());
  forces::virial_stress(view, u.data(), sums.data(), model.particle_volume, stress.data());
  for (const auto& spec : specs) {
    std::string text = "x,y,z,ux,uy,uz,sxx,syy,szz,syz,sxz,sxy,ply\n";
    char line[512];
    for (const auto p32 : select_profile(spec, model)) {
      const std::size_t p = static_cast<std::size_t>(p32);
      const double* x = &model.particles.position[3 * p];
      const double* d = &u[3 * p];
      const double* s = &stress[6 * p];
      const int written = std::snprintf(
          line, sizeof line,
          "%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%d\n", x[0],
          x[1], x[2], d[0], d[1], d[2], s[0], s[1], s[2], s[3], s[4], s[5],
          static_cast<int>(model.particles.ply[p]));
      text.append(line, static_cast<std::size_t>(std::max(written, 0)));
    }
    files.emplace_back(spec.name, std::move(text));
  }
  return files;
}

int write_profiles(const std::filesystem::path& directory,
                   const std::vector<config::ProfileSpec>& specs, const ModelParts& model,
                   const std::vector<double>& u) {
  const auto files = format_profiles(specs, model, u);
  if (files.empty()) return 0;
  const auto dir = directory / "profiles";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw RunError("cannot create the profiles directory '" + dir.string() + "': " + ec.message());
  for (const auto& [name, text] : files) write_file_atomically(dir / (name + ".csv"), text);
  return static_cast<int>(files.size());
}

}  // namespace lpm::output
