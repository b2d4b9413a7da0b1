#pragma once
// The decomposition of a distributed run (docs/distributed.md): the global particle order of
// lattice::fill_specimen (slowest axis outermost) cut into one contiguous range per process, each
// a whole number of core::FixedOrderSum blocks, so that every global sum is the serial one bit for
// bit. A range of that order is a slab of lattice planes across the slowest axis (ragged by less
// than one plane at its ends); a process builds only its planes plus two on each side, the ghost
// margin that the nonlocal shell sums reach (docs/theory.md §2). Plain functions of the plane
// counts, no communication: every process computes every process's layout the same way.
#include <array>
#include <cstdint>
#include <vector>

#include "lpm/lattice/lattice.hpp"

namespace lpm::distributed {

/// Global particle indices [begin, end).
struct Range {
  std::int64_t begin = 0, end = 0;
  std::int64_t size() const { return end - begin; }
};

struct SlabPartition {
  int axis = 0;                           // lattice::slowest_axis
  std::vector<std::int64_t> plane_start;  // planes + 1: global index of each plane's first particle
  std::vector<Range> owned;               // per process, in rank order; whole reduction blocks
  std::int64_t num_particles() const { return plane_start.back(); }
  int num_planes() const { return static_cast<int>(plane_start.size()) - 1; }
  /// The plane of global particle `g`.
  int plane_of(std::int64_t g) const;
};

/// Cut `per_plane` (lattice::particles_per_plane) into `processes` ranges of whole reduction
/// blocks, as even in blocks as the count allows. InputError when there are fewer blocks than
/// processes.
SlabPartition make_partition(const std::vector<std::int64_t>& per_plane, int axis, int processes);

/// Ghost segments, in the order they follow the owned particles in a process's store.
enum Segment : int { kInnerBefore = 0, kInnerAfter = 1, kOuterBefore = 2, kOuterAfter = 3 };

/// What process `rank` keeps: its owned range, then four ghost ranges. The inner ghosts (the plane
/// next to the slab and the rest of its ragged end planes) have all their bond partners in the
/// store, so their shell sums can be computed there; the outer ghosts (one more plane each side)
/// are only read.
struct LocalLayout {
  Range owned;
  std::array<Range, 4> ghosts;         // by Segment
  int first_plane = 0, end_plane = 0;  // the planes the store covers
  std::int64_t num_particles() const {
    std::int64_t n = owned.size();
    for (const auto& g : ghosts) n += g.size();
    return n;
  }
  /// Owned particles and inner ghosts: those whose shell sums the force pass computes.
  std::int64_t num_with_shell_sums() const {
    return owned.size() + ghosts[kInnerBefore].size() + ghosts[kInnerAfter].size();
  }
  /// Index in the store of the first particle of ghost segment `s`.
  std::int64_t segment_start(int s) const;
};

LocalLayout local_layout(const SlabPartition& partition, int rank);

/// The index in the whole lattice's order of every particle of the layout's store (owned, then
/// the ghost segments).
std::vector<std::int64_t> global_indices(const LocalLayout& layout);

/// Rearrange `planes` — lattice::fill_specimen of the layout's planes, in global order — into the
/// store's order: owned particles (num_owned), then the ghost segments (num_halo).
lattice::ParticleStore arrange(const lattice::ParticleStore& planes, const SlabPartition& partition,
                               const LocalLayout& layout);

/// One message of the ghost exchange: `count` particles starting at store index `first`, to or
/// from process `peer`; `tag` is the receiver's Segment.
struct Transfer {
  int peer = 0;
  std::int64_t first = 0, count = 0;
  int tag = 0;
};
struct ExchangePlan {
  std::vector<Transfer> receives, sends;
};

/// The messages of process `rank`: every ghost segment from the processes that own its particles,
/// and the slices of its owned range the other processes' segments need.
ExchangePlan exchange_plan(const SlabPartition& partition, int rank);

}  // namespace lpm::distributed
