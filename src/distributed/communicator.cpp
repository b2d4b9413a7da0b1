#include "lpm/distributed/communicator.hpp"

#include <algorithm>
#include <limits>

#include "lpm/core/reduce.hpp"

namespace lpm::distributed {

namespace {
int as_count(std::int64_t n) {
  if (n > std::numeric_limits<int>::max())
    throw RunError("an MPI message of more than 2^31 values; use more processes");
  return static_cast<int>(n);
}
}  // namespace

Communicator::Communicator(MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

void Communicator::set_partition(SlabPartition partition) {
  partition_ = std::move(partition);
  plan_ = exchange_plan(partition_, rank_);
  const auto block = static_cast<std::int64_t>(core::kReductionBlock);
  block_counts_.clear();
  for (const auto& r : partition_.owned)
    block_counts_.push_back(static_cast<int>((r.size() + block - 1) / block));
  requests_.resize(plan_.receives.size() + plan_.sends.size());
}

void Communicator::exchange_ghosts(double* values, int width) const {
  const double start = MPI_Wtime();
  std::size_t k = 0;
  for (const auto& t : plan_.receives)
    MPI_Irecv(values + width * t.first, as_count(width * t.count), MPI_DOUBLE, t.peer, t.tag, comm_,
              &requests_[k++]);
  for (const auto& t : plan_.sends)
    MPI_Isend(values + width * t.first, as_count(width * t.count), MPI_DOUBLE, t.peer, t.tag, comm_,
              &requests_[k++]);
  MPI_Waitall(static_cast<int>(k), requests_.data(), MPI_STATUSES_IGNORE);
  ++exchanges_;
  exchange_seconds_ += MPI_Wtime() - start;
}

std::int64_t Communicator::halo_bytes(int width) const {
  std::int64_t particles = 0;
  for (const auto& t : plan_.receives) particles += t.count;
  return particles * width * static_cast<std::int64_t>(sizeof(double));
}

void Communicator::sum_blocks(const double* partials, std::size_t blocks, int width,
                              double* total) const {
  const double start = MPI_Wtime();
  std::vector<int> counts(static_cast<std::size_t>(size_)), offsets(counts.size(), 0);
  for (std::size_t q = 0; q < counts.size(); ++q) {
    counts[q] = block_counts_[q] * width;
    if (q > 0) offsets[q] = offsets[q - 1] + counts[q - 1];
  }
  if (static_cast<int>(blocks) * width != counts[static_cast<std::size_t>(rank_)])
    throw RunError("sum_blocks: this process's block count does not match its partition");
  gathered_.resize(static_cast<std::size_t>(offsets.back() + counts.back()));
  MPI_Allgatherv(partials, counts[static_cast<std::size_t>(rank_)], MPI_DOUBLE, gathered_.data(),
                 counts.data(), offsets.data(), MPI_DOUBLE, comm_);
  // In global block order from zero, exactly as FixedOrderSum adds its blocks on one process.
  std::fill(total, total + width, 0.0);
  for (std::size_t b = 0; b < gathered_.size(); b += static_cast<std::size_t>(width))
    for (int k = 0; k < width; ++k) total[k] += gathered_[b + static_cast<std::size_t>(k)];
  block_sum_seconds_ += MPI_Wtime() - start;
}

std::vector<double> Communicator::gather_in_order(const std::vector<double>& local) const {
  const int mine = as_count(static_cast<std::int64_t>(local.size()));
  std::vector<int> counts(static_cast<std::size_t>(size_)), offsets(counts.size(), 0);
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  for (std::size_t q = 1; q < counts.size(); ++q) offsets[q] = offsets[q - 1] + counts[q - 1];
  std::vector<double> all(static_cast<std::size_t>(offsets.back() + counts.back()));
  MPI_Allgatherv(local.data(), mine, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                 MPI_DOUBLE, comm_);
  return all;
}

std::int64_t Communicator::sum(std::int64_t value) const {
  const double start = MPI_Wtime();
  std::int64_t total = 0;
  MPI_Allreduce(&value, &total, 1, MPI_INT64_T, MPI_SUM, comm_);
  ++reductions_;
  reduction_seconds_ += MPI_Wtime() - start;
  return total;
}

double Communicator::max(double value) const {
  const double start = MPI_Wtime();
  double largest = 0;
  MPI_Allreduce(&value, &largest, 1, MPI_DOUBLE, MPI_MAX, comm_);
  ++reductions_;
  reduction_seconds_ += MPI_Wtime() - start;
  return largest;
}

void Communicator::merge_ghost_flags(std::uint32_t* flags) const {
  const double start = MPI_Wtime();
  // Back: every ghost segment to the process it came from (the exchange plan reversed, each
  // message under its forward tag), OR-ed there into the owned slice it copies.
  std::size_t total = 0;
  for (const auto& t : plan_.sends) total += static_cast<std::size_t>(t.count);
  returned_.resize(total);
  std::size_t k = 0, offset = 0;
  for (const auto& t : plan_.sends) {
    MPI_Irecv(returned_.data() + offset, as_count(t.count), MPI_UINT32_T, t.peer, t.tag, comm_,
              &requests_[k++]);
    offset += static_cast<std::size_t>(t.count);
  }
  for (const auto& t : plan_.receives)
    MPI_Isend(flags + t.first, as_count(t.count), MPI_UINT32_T, t.peer, t.tag, comm_,
              &requests_[k++]);
  MPI_Waitall(static_cast<int>(k), requests_.data(), MPI_STATUSES_IGNORE);
  offset = 0;
  for (const auto& t : plan_.sends) {
    for (std::int64_t m = 0; m < t.count; ++m)
      flags[t.first + m] |= returned_[offset + static_cast<std::size_t>(m)];
    offset += static_cast<std::size_t>(t.count);
  }
  // Forth: the merged owned values to every ghost copy, as exchange_ghosts sends displacements.
  k = 0;
  for (const auto& t : plan_.receives)
    MPI_Irecv(flags + t.first, as_count(t.count), MPI_UINT32_T, t.peer, t.tag, comm_,
              &requests_[k++]);
  for (const auto& t : plan_.sends)
    MPI_Isend(flags + t.first, as_count(t.count), MPI_UINT32_T, t.peer, t.tag, comm_,
              &requests_[k++]);
  MPI_Waitall(static_cast<int>(k), requests_.data(), MPI_STATUSES_IGNORE);
  ++merges_;
  merge_seconds_ += MPI_Wtime() - start;
}

std::vector<std::uint8_t> Communicator::fold_in_rank_order(
    std::vector<std::uint8_t> state,
    const std::function<void(std::vector<std::uint8_t>&)>& step) const {
  const int bytes = as_count(static_cast<std::int64_t>(state.size()));
  constexpr int kTag = 30000;  // apart from the exchange plan's segment tags
  if (rank_ > 0) MPI_Recv(state.data(), bytes, MPI_BYTE, rank_ - 1, kTag, comm_, MPI_STATUS_IGNORE);
  step(state);
  if (rank_ + 1 < size_) MPI_Send(state.data(), bytes, MPI_BYTE, rank_ + 1, kTag, comm_);
  MPI_Bcast(state.data(), bytes, MPI_BYTE, size_ - 1, comm_);
  return state;
}

void Communicator::settle(int kind, const std::string& message) const {
  int worst = 0;
  MPI_Allreduce(&kind, &worst, 1, MPI_INT, MPI_MAX, comm_);
  if (worst == 0) return;
  // The lowest rank with the worst kind speaks for all.
  int speaker = 0, candidate = kind == worst ? rank_ : size_;
  MPI_Allreduce(&candidate, &speaker, 1, MPI_INT, MPI_MIN, comm_);
  int length = rank_ == speaker ? static_cast<int>(message.size()) : 0;
  MPI_Bcast(&length, 1, MPI_INT, speaker, comm_);
  std::string text =
      rank_ == speaker ? message : std::string(static_cast<std::size_t>(length), ' ');
  MPI_Bcast(text.data(), length, MPI_CHAR, speaker, comm_);
  if (worst == 2) throw InputError(text);
  throw RunError(text);
}

}  // namespace lpm::distributed
