#pragma once
// What a run split over several processes needs of the others (docs/distributed.md): the ghost
// copies of neighbouring particles brought up to date, and the global sums, formed so that they
// are bitwise the sums one process forms over the whole lattice. A single-process run has none
// (a null pointer wherever one is taken); the MPI implementation is distributed/communicator.hpp.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace lpm::core {

class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Bring this process's ghost copies in `values` (`width` per particle; the owned particles
  /// first, then the ghosts) up to date from the processes that own them.
  virtual void exchange_ghosts(double* values, int width) const = 0;
  /// `partials` holds this process's FixedOrderSum blocks (`width` values each), which are whole
  /// blocks of the global order: `total` (width values, the same on every process) is their sum
  /// in global block order, bitwise what a single process adds up (core/reduce.hpp).
  virtual void sum_blocks(const double* partials, std::size_t blocks, int width,
                          double* total) const = 0;
  /// The concatenation of every process's `local`, in rank order (which is the global particle
  /// order), on every process: for sums that run sequentially over a group's members.
  virtual std::vector<double> gather_in_order(const std::vector<double>& local) const = 0;
  /// Sum of a count over the processes.
  virtual std::int64_t sum(std::int64_t value) const = 0;
  /// Largest of `value` over the processes (exact: the same bits on every process).
  virtual double max(double value) const = 0;
  /// Per-particle bit flags (owned particles first, then the ghosts): every process's ghost
  /// copies are OR-ed into the owner's entry, then every ghost gets its owner's merged value, so
  /// that each particle's flags are the union of what any process set on any copy of it (the
  /// failure protocol's bond states and fragment labels, failure/shared_lattice.hpp).
  virtual void merge_ghost_flags(std::uint32_t* flags) const = 0;
  /// A fold over the global order that cannot be split, such as a streaming hash: process r
  /// receives `state` as process r − 1 left it (process 0 starts from its own), lets `step`
  /// change it (the same size on every process) and passes it on; every process returns the
  /// last process's result. P − 1 messages in sequence, then one broadcast.
  virtual std::vector<std::uint8_t> fold_in_rank_order(
      std::vector<std::uint8_t> state,
      const std::function<void(std::vector<std::uint8_t>&)>& step) const = 0;
};

}  // namespace lpm::core
