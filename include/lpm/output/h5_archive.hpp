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
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace lpm::output {

/// Archive format version written by H5Writer; H5Reader reads versions 1..kArchiveFormatVersion.
inline constexpr std::int64_t kArchiveFormatVersion = 1;

/// XXH64 of `size` bytes at `data` (the reference xxHash 64-bit algorithm, computed by libxxhash).
std::uint64_t xxh64(const void* data, std::size_t size, std::uint64_t seed = 0) noexcept;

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

  /// Write the format marker, close, fsync and rename over the target.
  void commit();

  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }
  [[nodiscard]] const std::filesystem::path& temporary() const noexcept { return temporary_; }
  [[nodiscard]] bool committed() const noexcept { return committed_; }

 private:
  void require_open(const std::string& what) const;
  void abandon() noexcept;

  std::filesystem::path target_;
  std::filesystem::path temporary_;
  std::int64_t file_ = -1;  // hid_t of the open temporary file, -1 when closed
  bool committed_ = false;
  bool owns_temporary_ = false;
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
