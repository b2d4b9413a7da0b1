#include "lpm/lattice/lattice.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "lpm/core/error.hpp"

namespace lpm::lattice {

int whole_spacings(double extent, double spacing, const std::string& what) {
  const double n = extent / spacing;
  const double rounded = std::round(n);
  if (!(rounded <= 1e9)) {  // also catches inf and NaN; beyond any lattice that fits in memory
    std::ostringstream msg;
    msg << what << " = " << extent << " is " << n << " particle spacings (2R = " << spacing
        << "), far more than any lattice that fits in memory; use a larger lattice.radius";
    throw InputError(msg.str());
  }
  if (n < 1.0 - 1e-6) {
    std::ostringstream msg;
    msg << what << " = " << extent
        << " is thinner than one particle layer (spacing 2R = " << spacing
        << "); use a smaller lattice.radius";
    throw InputError(msg.str());
  }
  if (std::abs(n - rounded) > 1e-6 * std::max(1.0, n)) {
    std::ostringstream msg;
    msg.precision(10);
    msg << what << " = " << extent << " is not a whole number of particle spacings 2R = " << spacing
        << " (it is " << n << " spacings); use " << std::floor(n) * spacing << " or "
        << std::ceil(n) * spacing << ", or change lattice.radius";
    throw InputError(msg.str());
  }
  return static_cast<int>(rounded);
}

Grid make_grid(double radius, double length, double width, const std::vector<double>& ply_thickness,
               std::vector<PlyLayers>& plies, std::vector<std::string>& warnings) {
  Grid grid;
  grid.radius = radius;
  const double h = grid.spacing();
  grid.nx = whole_spacings(length, h, "specimen.length");
  grid.ny = whole_spacings(width, h, "specimen.width");
  plies.clear();
  int layer = 0;
  for (std::size_t p = 0; p < ply_thickness.size(); ++p) {
    const std::string what = "laminate.plies[" + std::to_string(p) + "].thickness";
    const int n = whole_spacings(ply_thickness[p], h, what);
    if (n < 4) {
      warnings.push_back(what + ": only " + std::to_string(n) +
                         " particle layer(s) through the ply; through-thickness stresses need >= 4 "
                         "layers per ply to be accurate");
    }
    plies.push_back({layer, n});
    layer += n;
    if (layer > 1000000000) {
      throw InputError(
          "laminate.plies: the laminate is " + std::to_string(layer) +
          " particle layers thick, far more than any lattice that fits in memory; use a "
          "larger lattice.radius");
    }
  }
  if (ply_thickness.size() > 255)
    throw InputError("laminate.plies: at most 255 plies are supported");
  grid.nz = layer;
  // nx·ny·nz must not wrap around in the std::size_t products the callers form.
  if (const double sites = static_cast<double>(grid.nx) * grid.ny * grid.nz; sites > 1e15) {
    std::ostringstream msg;
    msg << "lattice.radius: the lattice would have " << sites << " sites (" << grid.nx << " x "
        << grid.ny << " x " << grid.nz
        << "), far more than any lattice that fits in memory; use a larger radius or a smaller "
           "specimen";
    throw InputError(msg.str());
  }
  return grid;
}

namespace {
bool inside_hole(const config::CutoutSpec& c, double x, double y) {
  const double dx = x - c.center[0], dy = y - c.center[1];
  return dx * dx + dy * dy < c.radius * c.radius;
}
}  // namespace

namespace {
bool removed_by_hole(const std::vector<config::CutoutSpec>& cutouts, double x, double y) {
  bool removed = false;
  for (const auto& c : cutouts)
    if (c.kind == config::CutoutSpec::Kind::hole && inside_hole(c, x, y)) removed = true;
  return removed;
}

// Loop order: the shortest axis innermost, so neighbours along it are adjacent in memory and
// neighbours along the others are at most one "column" or "sheet" away.
std::array<int, 3> loop_order(const Grid& grid) {
  const int n[3] = {grid.nx, grid.ny, grid.nz};
  std::array<int, 3> order = {0, 1, 2};
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return n[a] > n[b]; });
  return order;  // slowest first
}
}  // namespace

int slowest_axis(const Grid& grid) {
  return loop_order(grid)[0];
}

std::vector<std::int64_t> particles_per_plane(const Grid& grid,
                                              const std::vector<config::CutoutSpec>& cutouts) {
  const int n[3] = {grid.nx, grid.ny, grid.nz};
  const auto order = loop_order(grid);
  std::vector<std::int64_t> count(static_cast<std::size_t>(n[order[0]]), 0);
  int idx[3];
  for (idx[order[0]] = 0; idx[order[0]] < n[order[0]]; ++idx[order[0]])
    for (idx[order[1]] = 0; idx[order[1]] < n[order[1]]; ++idx[order[1]])
      for (idx[order[2]] = 0; idx[order[2]] < n[order[2]]; ++idx[order[2]])
        if (!removed_by_hole(cutouts, grid.coordinate(idx[0]), grid.coordinate(idx[1])))
          ++count[static_cast<std::size_t>(idx[order[0]])];
  return count;
}

ParticleStore fill_specimen(const Grid& grid, const std::vector<PlyLayers>& plies,
                            const std::vector<config::CutoutSpec>& cutouts) {
  const int n[3] = {grid.nx, grid.ny, grid.nz};
  return fill_specimen(grid, plies, cutouts, 0, n[slowest_axis(grid)]);
}

ParticleStore fill_specimen(const Grid& grid, const std::vector<PlyLayers>& plies,
                            const std::vector<config::CutoutSpec>& cutouts, int first_plane,
                            int end_plane) {
  std::vector<std::uint8_t> ply_of_layer(static_cast<std::size_t>(grid.nz));
  for (std::size_t p = 0; p < plies.size(); ++p)
    for (int k = 0; k < plies[p].num_layers; ++k)
      ply_of_layer[plies[p].first_layer + k] = static_cast<std::uint8_t>(p);

  const int n[3] = {grid.nx, grid.ny, grid.nz};
  const auto order = loop_order(grid);

  ParticleStore store;
  const std::size_t capacity = static_cast<std::size_t>(std::max(0, end_plane - first_plane)) *
                               static_cast<std::size_t>(n[order[1]]) * n[order[2]];
  store.site.reserve(3 * capacity);
  store.position.reserve(3 * capacity);
  store.ply.reserve(capacity);
  int idx[3];
  for (idx[order[0]] = first_plane; idx[order[0]] < end_plane; ++idx[order[0]]) {
    for (idx[order[1]] = 0; idx[order[1]] < n[order[1]]; ++idx[order[1]]) {
      for (idx[order[2]] = 0; idx[order[2]] < n[order[2]]; ++idx[order[2]]) {
        const double x = grid.coordinate(idx[0]), y = grid.coordinate(idx[1]),
                     z = grid.coordinate(idx[2]);
        if (removed_by_hole(cutouts, x, y)) continue;
        store.site.insert(store.site.end(), {idx[0], idx[1], idx[2]});
        store.position.insert(store.position.end(), {x, y, z});
        store.ply.push_back(ply_of_layer[idx[2]]);
      }
    }
  }
  store.num_owned = store.ply.size();
  return store;
}

}  // namespace lpm::lattice
