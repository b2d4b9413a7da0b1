#include "lpm/distributed/partition.hpp"

#include <algorithm>
#include <sstream>

#include "lpm/core/error.hpp"
#include "lpm/core/reduce.hpp"

namespace lpm::distributed {

int SlabPartition::plane_of(std::int64_t g) const {
  const auto it = std::upper_bound(plane_start.begin(), plane_start.end(), g);
  return static_cast<int>(it - plane_start.begin()) - 1;
}

SlabPartition make_partition(const std::vector<std::int64_t>& per_plane, int axis, int processes) {
  SlabPartition p;
  p.axis = axis;
  p.plane_start.assign(per_plane.size() + 1, 0);
  for (std::size_t k = 0; k < per_plane.size(); ++k)
    p.plane_start[k + 1] = p.plane_start[k] + per_plane[k];
  const std::int64_t n = p.num_particles();
  const auto block = static_cast<std::int64_t>(core::kReductionBlock);
  const std::int64_t blocks = (n + block - 1) / block;
  if (blocks < processes) {
    std::ostringstream msg;
    msg << "mpirun -np " << processes << ": the scene has " << n << " particles, " << blocks
        << " reduction block(s) of " << block
        << "; each process must own at least one whole block (docs/distributed.md), so run it on "
           "at most "
        << blocks << " process(es)";
    throw InputError(msg.str());
  }
  for (int r = 0; r < processes; ++r) {
    const std::int64_t first = blocks * r / processes, end = blocks * (r + 1) / processes;
    p.owned.push_back({first * block, std::min(n, end * block)});
  }
  return p;
}

LocalLayout local_layout(const SlabPartition& p, int rank) {
  LocalLayout l;
  l.owned = p.owned[static_cast<std::size_t>(rank)];
  const int planes = p.num_planes();
  const int lo = p.plane_of(l.owned.begin), hi = p.plane_of(l.owned.end - 1);
  auto start = [&](int plane) { return p.plane_start[std::clamp(plane, 0, planes)]; };
  l.ghosts[kInnerBefore] = {start(lo - 1), l.owned.begin};
  l.ghosts[kInnerAfter] = {l.owned.end, start(hi + 2)};
  l.ghosts[kOuterBefore] = {start(lo - 2), start(lo - 1)};
  l.ghosts[kOuterAfter] = {start(hi + 2), start(hi + 3)};
  l.first_plane = std::max(lo - 2, 0);
  l.end_plane = std::min(hi + 3, planes);
  return l;
}

std::int64_t LocalLayout::segment_start(int s) const {
  std::int64_t first = owned.size();
  for (int k = 0; k < s; ++k) first += ghosts[static_cast<std::size_t>(k)].size();
  return first;
}

std::vector<std::int64_t> global_indices(const LocalLayout& layout) {
  std::vector<std::int64_t> index;
  index.reserve(static_cast<std::size_t>(layout.num_particles()));
  for (std::int64_t g = layout.owned.begin; g < layout.owned.end; ++g) index.push_back(g);
  for (const auto& segment : layout.ghosts)
    for (std::int64_t g = segment.begin; g < segment.end; ++g) index.push_back(g);
  return index;
}

lattice::ParticleStore arrange(const lattice::ParticleStore& planes, const SlabPartition& p,
                               const LocalLayout& l) {
  const std::int64_t base = p.plane_start[static_cast<std::size_t>(l.first_plane)];
  lattice::ParticleStore out;
  const auto n = static_cast<std::size_t>(l.num_particles());
  out.site.reserve(3 * n);
  out.position.reserve(3 * n);
  out.ply.reserve(n);
  auto append = [&](const Range& range) {
    for (std::int64_t g = range.begin; g < range.end; ++g) {
      const auto k = static_cast<std::size_t>(g - base);
      out.site.insert(out.site.end(), &planes.site[3 * k], &planes.site[3 * k + 3]);
      out.position.insert(out.position.end(), &planes.position[3 * k], &planes.position[3 * k + 3]);
      out.ply.push_back(planes.ply[k]);
    }
  };
  append(l.owned);
  for (const auto& g : l.ghosts) append(g);
  out.num_owned = static_cast<std::size_t>(l.owned.size());
  out.num_halo = n - out.num_owned;
  return out;
}

ExchangePlan exchange_plan(const SlabPartition& p, int rank) {
  ExchangePlan plan;
  const int processes = static_cast<int>(p.owned.size());
  auto overlap = [](const Range& a, const Range& b) {
    return Range{std::max(a.begin, b.begin), std::min(a.end, b.end)};
  };
  const Range mine = p.owned[static_cast<std::size_t>(rank)];
  const LocalLayout own_layout = local_layout(p, rank);
  for (int q = 0; q < processes; ++q) {
    if (q == rank) continue;
    const Range theirs = p.owned[static_cast<std::size_t>(q)];
    const LocalLayout their_layout = local_layout(p, q);
    for (int s = 0; s < 4; ++s) {
      // What q owns of my segment s, and what I own of q's segment s.
      const Range& segment = own_layout.ghosts[static_cast<std::size_t>(s)];
      if (const Range in = overlap(segment, theirs); in.size() > 0)
        plan.receives.push_back(
            {q, own_layout.segment_start(s) + (in.begin - segment.begin), in.size(), s});
      if (const Range out = overlap(their_layout.ghosts[static_cast<std::size_t>(s)], mine);
          out.size() > 0)
        plan.sends.push_back({q, out.begin - mine.begin, out.size(), s});
    }
  }
  return plan;
}

}  // namespace lpm::distributed
