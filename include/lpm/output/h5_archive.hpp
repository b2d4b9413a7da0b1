#pragma once
// A small HDF5 "archive": named 1-D arrays, scalars and byte strings, with integrity checks.
// Checkpoints are built on top of it.
//
// On-disk format (format version 1):
//   * root attributes  lpm_format = "lpm-dr checkpoint" (fixed-length string),
//                      lpm_format_version = 1 (int64). Both are written by commit(), last, so a
//                      file that was never committed carries no marker.
//   * every entry is a dataset at its name ('/' separates groups, intermediate groups are created):
//       arrays   1-D, stored little-endian: float64, int64, int32, uint8, uint64
//       scalars  HDF5 scalar dataspace (read back as one-element arrays, too)
//       strings  fixed-length string, NULL-padded, scalar dataspace, bytes stored verbatim
//                (the empty string is a NULL dataspace)
//   * every dataset carries an attribute lpm_xxh64 (uint64): XXH64 (seed 0) of the payload's
//     little-endian bytes, verified on every read.
//   * superblock v2 / object headers v2 (HDF5 >= 1.8 readable): HDF5 checksums the metadata itself.
//
// Errors: H5Writer throws RunError when HDF5 or the file system fails (the run cannot save its
// state), std::invalid_argument for a bad or repeated name and std::logic_error for use after
// commit(). H5Reader throws InputError naming the file (and dataset) and what is wrong with it.
// HDF5's automatic error printing is switched off for the duration of each call.
//
// A distributed run (the MPI build, LPM_PARALLEL_HDF5) writes one archive from every process
// through parallel HDF5 (docs/distributed.md, "Checkpoints"): the arrays split over the
// processes are stored whole, in global order, each process writing its slice, and their
// checksum is the XXH64 of the whole payload (xxh64_in_rank_order), so the file is the one a
// single process writes and reads back with the same checks.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "lpm/core/collective.hpp"

#if defined(LPM_PARALLEL_HDF5)
#include <mpi.h>
#endif

namespace lpm::output {

/// Archive format version written by H5Writer; H5Reader reads versions 1..kArchiveFormatVersion.
inline constexpr std::int64_t kArchiveFormatVersion = 1;

/// XXH64 of `size` bytes at `data` (the reference xxHash 64-bit algorithm, computed by libxxhash).
std::uint64_t xxh64(const void* data, std::size_t size, std::uint64_t seed = 0) noexcept;

/// XXH64 (seed 0) of each of several payloads that the processes hold in consecutive slices, in
/// rank order (`parts[k]`: this process's slice of payload k): on every process, the xxh64 of each
/// whole payload, whatever the number of processes (the streaming state is passed along them,
/// core::Collective::fold_in_rank_order). With no collective, the xxh64 of each part.
std::vector<std::uint64_t> xxh64_in_rank_order(
    const core::Collective* collective, const std::vector<std::span<const std::uint8_t>>& parts);

/// The same with each slice generated in pieces: `produce[k](feed)` calls `feed` with this
/// process's slice of payload k in consecutive pieces (how it cuts them does not matter), so that
/// a long slice need not be held in memory at once.
using SliceProducer =
    std::function<void(const std::function<void(std::span<const std::uint8_t>)>& feed)>;
std::vector<std::uint64_t> xxh64_in_rank_order(const core::Collective* collective,
                                               const std::vector<SliceProducer>& produce);

/// Writes an archive to a temporary sibling of `target`; commit() flushes, closes, fsyncs and
/// renames it over `target` atomically. Destroying an uncommitted writer removes the temporary
/// and leaves `target` untouched.
class H5Writer {
 public:
  explicit H5Writer(std::filesystem::path target);
  ~H5Writer();
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;
  H5Writer(H5Writer&& other) noexcept;
  H5Writer& operator=(H5Writer&& other) noexcept;

  void put(const std::string& name, std::span<const double> values);
  void put(const std::string& name, std::span<const std::int64_t> values);
  void put(const std::string& name, std::span<const std::int32_t> values);
  void put(const std::string& name, std::span<const std::uint8_t> values);
  void put(const std::string& name, std::span<const std::uint64_t> values);
  /// Arbitrary bytes (embedded and trailing NULs included), e.g. version, scene hash, CSV text.
  void put_string(const std::string& name, const std::string& value);
  void put_scalar(const std::string& name, double value);
  void put_scalar(const std::string& name, std::int64_t value);

#if defined(LPM_PARALLEL_HDF5)
  /// One archive written by every process of `comm`, which all make the writer with the same
  /// target and then the same calls in the same order. put, put_string and put_scalar store
  /// process 0's values (which must be every process's); put_part stores one process's slice of
  /// an array split over them. Every call ends agreed: a failure on any process throws a RunError
  /// on every process. commit() renames the file on process 0.
  H5Writer(std::filesystem::path target, MPI_Comm comm);
  /// Values [offset, offset + part.size()) of the `total` of array `name`, whose XXH64 over all of
  /// them is `checksum` (xxh64_in_rank_order: the same on every process).
  void put_part(const std::string& name, std::span<const double> part, std::uint64_t offset,
                std::uint64_t total, std::uint64_t checksum);
  void put_part(const std::string& name, std::span<const std::uint8_t> part, std::uint64_t offset,
                std::uint64_t total, std::uint64_t checksum);
#endif

  /// Write the format marker, close, fsync and rename over the target.
  void commit();

  [[nodiscard]] const std::filesystem::path& target() const noexcept {
    return target_;
  }
  [[nodiscard]] const std::filesystem::path& temporary() const noexcept {
    return temporary_;
  }
  [[nodiscard]] bool committed() const noexcept {
    return committed_;
  }

 private:
  void require_open(const std::string& what) const;
  void abandon() noexcept;
  // Runs `work`; in a distributed archive every process then learns whether it failed on any,
  // and all throw a RunError if so (naming `what` where it did not fail).
  void agreed(const std::function<void()>& work, const std::string& what);
  void write_string(const std::string& name, const std::string& value);

  std::filesystem::path target_;
  std::filesystem::path temporary_;
  std::int64_t file_ = -1;  // hid_t of the open temporary file, -1 when closed
  bool committed_ = false;
  bool owns_temporary_ = false;
#if defined(LPM_PARALLEL_HDF5)
  MPI_Comm comm_ = MPI_COMM_NULL;  // a distributed archive's processes; null: this process's own
  int rank_ = 0;
#endif
};

/// Opens and validates an archive; every read verifies the dataset's checksum.
class H5Reader {
 public:
  /// InputError: missing/unreadable file, not an HDF5 file, truncated or damaged, not an lpm-dr
  /// archive (no format marker), or written by a newer format version.
  explicit H5Reader(const std::filesystem::path& path);
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;
  H5Reader(H5Reader&& other) noexcept;
  H5Reader& operator=(H5Reader&& other) noexcept;

  /// True if a dataset of that name exists (false for groups and invalid names).
  [[nodiscard]] bool has(const std::string& name) const;
  /// All dataset names, sorted.
  [[nodiscard]] std::vector<std::string> names() const;

  // InputError if missing, of another type or shape, corrupted, or (with expected_count) of
  // another length.
  [[nodiscard]] std::vector<double> get_f64(const std::string& name) const;
  [[nodiscard]] std::vector<double> get_f64(const std::string& name,
                                            std::size_t expected_count) const;
  [[nodiscard]] std::vector<std::int64_t> get_i64(const std::string& name) const;
  [[nodiscard]] std::vector<std::int64_t> get_i64(const std::string& name,
                                                  std::size_t expected_count) const;
  [[nodiscard]] std::vector<std::int32_t> get_i32(const std::string& name) const;
  [[nodiscard]] std::vector<std::int32_t> get_i32(const std::string& name,
                                                  std::size_t expected_count) const;
  [[nodiscard]] std::vector<std::uint8_t> get_u8(const std::string& name) const;
  [[nodiscard]] std::vector<std::uint8_t> get_u8(const std::string& name,
                                                 std::size_t expected_count) const;
  [[nodiscard]] std::vector<std::uint64_t> get_u64(const std::string& name) const;
  [[nodiscard]] std::vector<std::uint64_t> get_u64(const std::string& name,
                                                   std::size_t expected_count) const;
  [[nodiscard]] std::string get_string(const std::string& name) const;
  /// Values [offset, offset + count) of a 1-D array of `expected_total` values, unverified (a
  /// slice cannot be checked alone): a distributed restart reads its slices and checks them
  /// all at once against stored_checksum (xxh64_in_rank_order).
  [[nodiscard]] std::vector<double> get_f64_part(const std::string& name, std::size_t offset,
                                                 std::size_t count,
                                                 std::size_t expected_total) const;
  [[nodiscard]] std::vector<std::uint8_t> get_u8_part(const std::string& name, std::size_t offset,
                                                      std::size_t count,
                                                      std::size_t expected_total) const;
  /// The checksum stored with a dataset (InputError if it has none).
  [[nodiscard]] std::uint64_t stored_checksum(const std::string& name) const;
  /// A one-element float64 / int64 dataset (put_scalar, or put of a one-element array).
  [[nodiscard]] double scalar_f64(const std::string& name) const;
  [[nodiscard]] std::int64_t scalar_i64(const std::string& name) const;

  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  [[nodiscard]] std::int64_t format_version() const noexcept { return format_version_; }

 private:
  std::filesystem::path path_;
  std::int64_t file_ = -1;  // hid_t
  std::uintmax_t file_size_ = 0;
  std::int64_t format_version_ = 0;
};

}  // namespace lpm::output
