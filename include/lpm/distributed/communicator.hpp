#pragma once
// The MPI side of a distributed run (docs/distributed.md): core::Collective over an MPI
// communicator and a SlabPartition. The ghost exchange sends contiguous slices of the owners'
// displacement arrays straight into the receivers' ghost segments (no packing: a segment is a
// contiguous range of the global order, distributed/partition.hpp); the global sums gather the
// per-block partials and add them in global block order on every process.
#include <mpi.h>

#include <string>
#include <vector>

#include "lpm/core/collective.hpp"
#include "lpm/core/error.hpp"
#include "lpm/distributed/partition.hpp"

namespace lpm::distributed {

class Communicator final : public core::Collective {
 public:
  /// `comm` is used, not owned (MPI_COMM_WORLD from the executable).
  explicit Communicator(MPI_Comm comm);
  /// The decomposition the exchange and the block sums follow; before it, only agree() and sum().
  void set_partition(SlabPartition partition);
  const SlabPartition& partition() const { return partition_; }

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void exchange_ghosts(double* values, int width) const override;
  void sum_blocks(const double* partials, std::size_t blocks, int width,
                  double* total) const override;
  std::vector<double> gather_in_order(const std::vector<double>& local) const override;
  std::int64_t sum(std::int64_t value) const override;
  double max(double value) const override;
  void merge_ghost_flags(std::uint32_t* flags) const override;
  std::vector<std::uint8_t> fold_in_rank_order(
      std::vector<std::uint8_t> state,
      const std::function<void(std::vector<std::uint8_t>&)>& step) const override;
  /// The MPI communicator, for collective file output (parallel HDF5).
  MPI_Comm mpi_comm() const { return comm_; }

  /// Bytes one exchange of `width` doubles per particle receives on this process.
  std::int64_t halo_bytes(int width) const;
  /// Ghost exchanges so far, and the seconds spent in them and in sum_blocks (waiting included:
  /// a process that waits for a slower one shows the imbalance here).
  std::int64_t exchanges() const { return exchanges_; }
  double exchange_seconds() const { return exchange_seconds_; }
  double block_sum_seconds() const { return block_sum_seconds_; }
  /// The failure protocol's traffic (failure/shared_lattice.hpp): flag merges and scalar
  /// reductions (sum, max) so far, and the seconds in them (waiting included).
  std::int64_t merges() const { return merges_; }
  double merge_seconds() const { return merge_seconds_; }
  std::int64_t reductions() const { return reductions_; }
  double reduction_seconds() const { return reduction_seconds_; }

  /// Run `work` on every process and agree on its outcome: if it threw an InputError or a
  /// RunError on any process, every process throws the same (the error of the lowest such rank,
  /// InputError before RunError), so all exit with the same code. `work` must not communicate
  /// after a point where it may throw on one process only.
  template <class Work>
  auto agree(Work&& work) const -> decltype(work()) {
    int kind = 0;  // 0 none, 1 RunError, 2 InputError
    std::string message;
    if constexpr (std::is_void_v<decltype(work())>) {
      try {
        work();
      } catch (const InputError& e) {
        kind = 2, message = e.what();
      } catch (const RunError& e) {
        kind = 1, message = e.what();
      }
      settle(kind, message);
    } else {
      decltype(work()) result{};
      try {
        result = work();
      } catch (const InputError& e) {
        kind = 2, message = e.what();
      } catch (const RunError& e) {
        kind = 1, message = e.what();
      }
      settle(kind, message);
      return result;
    }
  }

 private:
  /// Throws on every process when `kind` is non-zero on any of them.
  void settle(int kind, const std::string& message) const;

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  SlabPartition partition_;
  ExchangePlan plan_;
  std::vector<int> block_counts_;  // reduction blocks per process
  mutable std::vector<MPI_Request> requests_;
  mutable std::vector<double> gathered_;
  mutable std::vector<std::uint32_t> returned_;  // merge_ghost_flags: the ghosts sent back
  mutable std::int64_t exchanges_ = 0;
  mutable double exchange_seconds_ = 0, block_sum_seconds_ = 0;
  mutable std::int64_t merges_ = 0, reductions_ = 0;
  mutable double merge_seconds_ = 0, reduction_seconds_ = 0;
};

}  // namespace lpm::distributed
