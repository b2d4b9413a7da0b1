#pragma once
// Fixed-order parallel reductions: the index range is cut into blocks of a fixed size that does
// not depend on the thread count; each block is summed sequentially, then the block sums are
// added in block order. Same inputs → bitwise-same result for any number of threads.
#include <array>
#include <cstddef>
#include <vector>

#include "lpm/core/collective.hpp"

namespace lpm::core {

inline constexpr std::size_t kReductionBlock = 2048;

/// Below this many particles a loop runs on one thread: the fork/join cost (large on a busy,
/// oversubscribed machine) outweighs the work. Results do not depend on it.
inline constexpr std::ptrdiff_t kParallelMinParticles = 8192;

/// Scratch space for K simultaneous sums; allocate once, reuse in loops (no allocation inside).
template <int K>
class FixedOrderSum {
 public:
  explicit FixedOrderSum(std::size_t n)
      : n_(n), partial_((n + kReductionBlock - 1) / kReductionBlock) {}
  /// Over a process's owned particles of a distributed run: the totals are global
  /// (core/collective.hpp), the same bits on every process and for any number of them.
  FixedOrderSum(std::size_t n, const Collective* collective) : FixedOrderSum(n) {
    collective_ = collective;
  }

  /// body(i, acc) adds particle i's contributions into acc[0..K-1].
  template <class Body>
  std::array<double, K> operator()(Body&& body) {
    const std::ptrdiff_t blocks = static_cast<std::ptrdiff_t>(partial_.size());
#pragma omp parallel for schedule(static) if (static_cast <std::ptrdiff_t>(n_) > \
                                              kParallelMinParticles)
    for (std::ptrdiff_t blk = 0; blk < blocks; ++blk) {
      std::array<double, K> acc{};
      const std::size_t lo = static_cast<std::size_t>(blk) * kReductionBlock;
      const std::size_t hi = std::min(n_, lo + kReductionBlock);
      for (std::size_t i = lo; i < hi; ++i) body(i, acc);
      partial_[static_cast<std::size_t>(blk)] = acc;
    }
    std::array<double, K> total{};
    if (collective_) {
      collective_->sum_blocks(partial_.empty() ? nullptr : partial_.front().data(), partial_.size(),
                              K, total.data());
      return total;
    }
    for (const auto& p : partial_)
      for (int k = 0; k < K; ++k) total[k] += p[k];
    return total;
  }

 private:
  std::size_t n_;
  static_assert(sizeof(std::array<double, K>) == K * sizeof(double),
                "the partials are handed to Collective::sum_blocks as one flat array");
  std::vector<std::array<double, K>> partial_;
  const Collective* collective_ = nullptr;
};

}  // namespace lpm::core
