#include "lpm/output/h5_archive.hpp"

#include <hdf5.h>
// The streaming state's full type, so that it can be passed between processes
// (xxh64_in_rank_order).
#define XXH_STATIC_LINKING_ONLY
#include <xxhash.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <type_traits>
#include <utility>

#include "lpm/core/error.hpp"
#include "lpm/output/atomic_file.hpp"

namespace lpm::output {

static_assert(std::is_same_v<hid_t, std::int64_t>, "the header stores hid_t as std::int64_t");

namespace {

constexpr const char* kFormatAttribute = "lpm_format";
constexpr const char* kFormatVersionAttribute = "lpm_format_version";
constexpr const char* kFormatMarker = "lpm-dr checkpoint";
constexpr const char* kChecksumAttribute = "lpm_xxh64";

// ---------------------------------------------------------------------------------------------
// XXH64 (libxxhash)

template <class T>
T byteswapped(T v) noexcept {
  auto bytes = std::bit_cast<std::array<unsigned char, sizeof(T)>>(v);
  std::reverse(bytes.begin(), bytes.end());
  return std::bit_cast<T>(bytes);
}

/// Owns a libxxhash streaming state (XXH64_createState / XXH64_freeState).
class Xxh64Stream {
 public:
  explicit Xxh64Stream(std::uint64_t seed) : state_(XXH64_createState()) {
    if (!state_) throw std::bad_alloc();
    if (XXH64_reset(state_.get(), seed) != XXH_OK) throw std::logic_error("XXH64_reset failed");
  }

  void update(const void* data, std::size_t size) {
    if (XXH64_update(state_.get(), data, size) != XXH_OK)
      throw std::logic_error("XXH64_update failed");
  }

  [[nodiscard]] std::uint64_t digest() const noexcept { return XXH64_digest(state_.get()); }

 private:
  struct Free {
    void operator()(XXH64_state_t* state) const noexcept { XXH64_freeState(state); }
  };
  std::unique_ptr<XXH64_state_t, Free> state_;
};

/// Checksum of the values' little-endian byte representation (the bytes stored in the file).
/// Big-endian hosts hash byte-swapped copies chunk by chunk.
template <class T>
std::uint64_t checksum_le(std::span<const T> values) {
  if constexpr (std::endian::native == std::endian::little || sizeof(T) == 1) {
    return xxh64(values.data(), values.size_bytes());
  } else {
    Xxh64Stream state(0);
    T chunk[512];
    for (std::size_t i = 0; i < values.size(); i += 512) {
      const std::size_t n = std::min<std::size_t>(512, values.size() - i);
      for (std::size_t k = 0; k < n; ++k) chunk[k] = byteswapped(values[i + k]);
      state.update(chunk, n * sizeof(T));
    }
    return state.digest();
  }
}

// ---------------------------------------------------------------------------------------------
// HDF5 plumbing

/// Switches HDF5's automatic error printing off for the lifetime of the object (restoring the
/// previous handler afterwards) and clears the error stack so failures can be described.
class ErrorSilencer {
 public:
  ErrorSilencer() noexcept {
    if (H5Eget_auto2(H5E_DEFAULT, &func_, &data_) < 0) {
      func_ = nullptr;
      data_ = nullptr;
    }
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    H5Eclear2(H5E_DEFAULT);
  }
  ~ErrorSilencer() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  ErrorSilencer(const ErrorSilencer&) = delete;
  ErrorSilencer& operator=(const ErrorSilencer&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

herr_t deepest_error(unsigned n, const H5E_error2_t* err, void* out) {
  if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(out) = err->desc;
  return 0;
}

/// The innermost message on HDF5's error stack (then cleared); empty if there is none.
std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, deepest_error, &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason;
}

std::string with_reason(std::string message) {
  const std::string reason = hdf5_reason();
  if (!reason.empty()) message += " (HDF5: " + reason + ")";
  return message;
}

/// Owning HDF5 identifier.
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() noexcept = default;
  explicit Handle(hid_t id) noexcept : id_(id) {}
  ~Handle() { reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool valid() const noexcept { return id_ >= 0; }
  void reset() noexcept {
    if (id_ >= 0) Close(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using Attribute = Handle<H5Aclose>;
using PropertyList = Handle<H5Pclose>;
using Object = Handle<H5Oclose>;

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

/// Split "a/b/c" into components; nullopt if the name is empty, absolute, has empty components
/// or '.'/'..' components.
std::optional<std::vector<std::string>> split_name(const std::string& name) {
  if (name.empty()) return std::nullopt;
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = name.find('/', start);
    std::string part =
        name.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (part.empty() || part == "." || part == "..") return std::nullopt;
    parts.push_back(std::move(part));
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return parts;
}

void require_valid_name(const std::string& name) {
  if (!split_name(name)) {
    throw std::invalid_argument("invalid archive entry name '" + name +
                                "' (expected non-empty components separated by '/')");
  }
}

/// Does a link of that (valid) name exist, walking the path component by component?
bool link_exists(hid_t file, const std::string& name) {
  const auto parts = split_name(name);
  if (!parts) return false;
  std::string prefix;
  for (const auto& part : *parts) {
    if (!prefix.empty()) prefix += '/';
    prefix += part;
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
  }
  return true;
}

bool is_dataset(hid_t file, const std::string& name) {
  if (!link_exists(file, name)) return false;
  const Object object(H5Oopen(file, name.c_str(), H5P_DEFAULT));
  if (!object.valid()) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  return H5Iget_type(object.get()) == H5I_DATASET;
}

PropertyList file_access_properties() {
  PropertyList fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (!fapl.valid()) return fapl;
    // Superblock/object header v2 carry checksums of their own; readable by HDF5 >= 1.8.
#if H5_VERSION_GE(1, 10, 2)
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18);
#else
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
#endif
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  // Writers use a private temporary and readers see only renamed, complete files, so HDF5's
  // advisory locks buy nothing; they fail on some parallel file systems.
#if H5_VERSION_GE(1, 10, 7)
  H5Pset_file_locking(fapl.get(), false, true);
#endif
  return fapl;
}

Datatype fixed_string_type(std::size_t size) {
  Datatype type(H5Tcopy(H5T_C_S1));
  if (type.valid() && (H5Tset_size(type.get(), std::max<std::size_t>(size, 1)) < 0 ||
                       H5Tset_strpad(type.get(), H5T_STR_NULLPAD) < 0)) {
    type.reset();
  }
  return type;
}

template <class T>
struct TypeInfo;
template <>
struct TypeInfo<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
  static constexpr const char* name = "float64";
};
template <>
struct TypeInfo<std::int64_t> {
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t memory() { return H5T_NATIVE_INT64; }
  static constexpr const char* name = "int64";
};
template <>
struct TypeInfo<std::int32_t> {
  static hid_t file() { return H5T_STD_I32LE; }
  static hid_t memory() { return H5T_NATIVE_INT32; }
  static constexpr const char* name = "int32";
};
template <>
struct TypeInfo<std::uint8_t> {
  static hid_t file() { return H5T_STD_U8LE; }
  static hid_t memory() { return H5T_NATIVE_UINT8; }
  static constexpr const char* name = "uint8";
};
template <>
struct TypeInfo<std::uint64_t> {
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t memory() { return H5T_NATIVE_UINT64; }
  static constexpr const char* name = "uint64";
};

/// "float64", "int32", "a string", ... for error messages.
std::string describe_type(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t bits = 8 * H5Tget_size(type);
  switch (cls) {
    case H5T_INTEGER:
      return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") +
             std::to_string(bits) + " values";
    case H5T_FLOAT:
      return "float" + std::to_string(bits) + " values";
    case H5T_STRING:
      return "a string";
    default:
      return "values of an unsupported type";
  }
}

void write_attribute(hid_t object, const char* name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  const Dataspace space(H5Screate(H5S_SCALAR));
  if (!space.valid()) throw std::runtime_error("cannot create dataspace");
  const Attribute attr(H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr.get(), memory_type, value) < 0) {
    throw std::runtime_error(std::string("cannot write attribute '") + name + "'");
  }
}

/// Context for reads: the file's name (for messages), its id and its size on disk.
struct ReadContext {
  const std::filesystem::path& path;
  hid_t file;
  std::uintmax_t file_size;

  [[nodiscard]] InputError error(const std::string& name, const std::string& what) const {
    return InputError(quoted(path) + ": dataset '" + name + "' " + what);
  }

  Dataset open(const std::string& name) const {
    if (!split_name(name)) throw error(name, "is missing (invalid name)");
    if (!is_dataset(file, name)) throw error(name, "is missing");
    Dataset ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
    if (!ds.valid()) throw error(name, with_reason("cannot be opened; the file is damaged"));
    return ds;
  }

  void verify(const std::string& name, hid_t ds, std::uint64_t actual) const {
    if (H5Aexists(ds, kChecksumAttribute) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      throw error(name, "has no checksum (not written by lpm-dr?)");
    }
    const Attribute attr(H5Aopen(ds, kChecksumAttribute, H5P_DEFAULT));
    std::uint64_t stored = 0;
    if (!attr.valid() || H5Aread(attr.get(), H5T_NATIVE_UINT64, &stored) < 0) {
      throw error(name, with_reason("is corrupted (checksum unreadable)"));
    }
    if (stored != actual) throw error(name, "is corrupted (checksum mismatch)");
  }

  template <class T>
  std::vector<T> read_array(const std::string& name,
                            std::optional<std::size_t> expected_count) const {
    const ErrorSilencer silence;
    const Dataset ds = open(name);
    const Datatype type(H5Dget_type(ds.get()));
    if (!type.valid()) throw error(name, with_reason("is corrupted (type unreadable)"));
    if (H5Tequal(type.get(), TypeInfo<T>::file()) <= 0) {
      throw error(name, "holds " + describe_type(type.get()) + ", expected " + TypeInfo<T>::name +
                            " values");
    }
    const Dataspace space(H5Dget_space(ds.get()));
    if (!space.valid()) throw error(name, with_reason("is corrupted (shape unreadable)"));
    std::size_t count = 0;
    const H5S_class_t shape = H5Sget_simple_extent_type(space.get());
    if (shape == H5S_SCALAR) {
      count = 1;
    } else if (shape == H5S_SIMPLE && H5Sget_simple_extent_ndims(space.get()) == 1) {
      hsize_t dims[1] = {0};
      H5Sget_simple_extent_dims(space.get(), dims, nullptr);
      count = static_cast<std::size_t>(dims[0]);
    } else {
      throw error(name, "is not a one-dimensional array");
    }
    if (count > file_size_limit<T>()) {
      throw error(name, "is corrupted (claims " + std::to_string(count) +
                            " values, more than the file holds)");
    }
    if (expected_count && count != *expected_count) {
      throw error(name, "has " + std::to_string(count) + " values, expected " +
                            std::to_string(*expected_count));
    }
    std::vector<T> values(count);
    if (count > 0 && H5Dread(ds.get(), TypeInfo<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                             values.data()) < 0) {
      throw error(name, with_reason("is corrupted (cannot be read)"));
    }
    verify(name, ds.get(), checksum_le(std::span<const T>(values)));
    return values;
  }

  template <class T>
  std::vector<T> read_slice(const std::string& name, std::size_t offset, std::size_t count,
                            std::size_t expected_total) const {
    const ErrorSilencer silence;
    const Dataset ds = open(name);
    const Datatype type(H5Dget_type(ds.get()));
    if (!type.valid()) throw error(name, with_reason("is corrupted (type unreadable)"));
    if (H5Tequal(type.get(), TypeInfo<T>::file()) <= 0)
      throw error(name, "holds " + describe_type(type.get()) + ", expected " + TypeInfo<T>::name +
                            " values");
    const Dataspace space(H5Dget_space(ds.get()));
    if (!space.valid()) throw error(name, with_reason("is corrupted (shape unreadable)"));
    hsize_t dims[1] = {0};
    if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE ||
        H5Sget_simple_extent_ndims(space.get()) != 1)
      throw error(name, "is not a one-dimensional array");
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    if (static_cast<std::size_t>(dims[0]) != expected_total)
      throw error(name, "has " + std::to_string(dims[0]) + " values, expected " +
                            std::to_string(expected_total));
    if (offset + count > expected_total)
      throw std::logic_error("read_slice: the slice lies outside the array");
    std::vector<T> values(count);
    if (count == 0) return values;
    const hsize_t start[1] = {static_cast<hsize_t>(offset)};
    const hsize_t length[1] = {static_cast<hsize_t>(count)};
    const Dataspace memory(H5Screate_simple(1, length, nullptr));
    if (!memory.valid() ||
        H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, length, nullptr) < 0 ||
        H5Dread(ds.get(), TypeInfo<T>::memory(), memory.get(), space.get(), H5P_DEFAULT,
                values.data()) < 0)
      throw error(name, with_reason("is corrupted (cannot be read)"));
    return values;
  }

  std::uint64_t checksum_of(const std::string& name) const {
    const ErrorSilencer silence;
    const Dataset ds = open(name);
    if (H5Aexists(ds.get(), kChecksumAttribute) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      throw error(name, "has no checksum (not written by lpm-dr?)");
    }
    const Attribute attr(H5Aopen(ds.get(), kChecksumAttribute, H5P_DEFAULT));
    std::uint64_t stored = 0;
    if (!attr.valid() || H5Aread(attr.get(), H5T_NATIVE_UINT64, &stored) < 0)
      throw error(name, with_reason("is corrupted (checksum unreadable)"));
    return stored;
  }

  template <class T>
  [[nodiscard]] std::size_t file_size_limit() const {
    return static_cast<std::size_t>(file_size / sizeof(T));
  }

  std::string read_string(const std::string& name) const {
    const ErrorSilencer silence;
    const Dataset ds = open(name);
    const Datatype type(H5Dget_type(ds.get()));
    if (!type.valid()) throw error(name, with_reason("is corrupted (type unreadable)"));
    if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) != 0) {
      throw error(name, "holds " + describe_type(type.get()) + ", expected a fixed-length string");
    }
    const Dataspace space(H5Dget_space(ds.get()));
    if (!space.valid()) throw error(name, with_reason("is corrupted (shape unreadable)"));
    std::string value;
    const H5S_class_t shape = H5Sget_simple_extent_type(space.get());
    if (shape == H5S_SCALAR) {
      const std::size_t size = H5Tget_size(type.get());
      if (size > file_size)
        throw error(name, "is corrupted (claims more bytes than the file holds)");
      value.resize(size);
      if (H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, value.data()) < 0) {
        throw error(name, with_reason("is corrupted (cannot be read)"));
      }
    } else if (shape != H5S_NULL) {
      throw error(name, "is not a single string");
    }
    verify(name, ds.get(), xxh64(value.data(), value.size()));
    return value;
  }
};

}  // namespace

std::uint64_t xxh64(const void* data, std::size_t size, std::uint64_t seed) noexcept {
  return XXH64(data, size, seed);
}

std::vector<std::uint64_t> xxh64_in_rank_order(const core::Collective* collective,
                                               const std::vector<SliceProducer>& produce) {
  static_assert(std::endian::native == std::endian::little,
                "the slices are hashed as stored: little-endian");
  // The states of the K streams side by side; a copy of the same binary's POD struct on every
  // process, so its bytes mean the same there.
  constexpr std::size_t kState = sizeof(XXH64_state_t);
  std::vector<std::uint8_t> states(produce.size() * kState);
  XXH64_state_t state;
  for (std::size_t k = 0; k < produce.size(); ++k) {
    XXH64_reset(&state, 0);
    std::memcpy(states.data() + k * kState, &state, kState);
  }
  const auto step = [&](std::vector<std::uint8_t>& s) {
    for (std::size_t k = 0; k < produce.size(); ++k) {
      std::memcpy(&state, s.data() + k * kState, kState);
      produce[k]([&](std::span<const std::uint8_t> piece) {
        XXH64_update(&state, piece.data(), piece.size());
      });
      std::memcpy(s.data() + k * kState, &state, kState);
    }
  };
  if (collective)
    states = collective->fold_in_rank_order(std::move(states), step);
  else
    step(states);
  std::vector<std::uint64_t> digests;
  for (std::size_t k = 0; k < produce.size(); ++k) {
    std::memcpy(&state, states.data() + k * kState, kState);
    digests.push_back(XXH64_digest(&state));
  }
  return digests;
}

std::vector<std::uint64_t> xxh64_in_rank_order(
    const core::Collective* collective, const std::vector<std::span<const std::uint8_t>>& parts) {
  std::vector<SliceProducer> produce;
  for (const auto& part : parts) produce.emplace_back([part](const auto& feed) { feed(part); });
  return xxh64_in_rank_order(collective, produce);
}

// ---------------------------------------------------------------------------------------------
// H5Writer

namespace {

/// How a dataset's values reach the file: from this process alone, or (a distributed archive)
/// collectively, process 0's whole values or each process's slice [offset, offset + count) of
/// `total`.
struct Transfer {
  bool collective = false;
  int rank = 0;
  bool slice = false;
  std::uint64_t offset = 0, total = 0;
#if defined(LPM_PARALLEL_HDF5)
  MPI_Comm comm = MPI_COMM_NULL;
#endif
};

template <class T>
void write_dataset(hid_t file, const std::string& name, const T* data, std::size_t count,
                   bool scalar, hid_t file_type, hid_t memory_type, std::uint64_t checksum,
                   const Transfer& transfer = {}) {
  require_valid_name(name);
  if (link_exists(file, name))
    throw std::invalid_argument("archive entry '" + name + "' was already written");
  for (std::size_t slash = name.find('/'); slash != std::string::npos;
       slash = name.find('/', slash + 1)) {
    const std::string parent = name.substr(0, slash);
    if (is_dataset(file, parent)) {
      throw std::invalid_argument("archive entry '" + name + "': '" + parent +
                                  "' is a dataset, not a group");
    }
  }

  const PropertyList lcpl(H5Pcreate(H5P_LINK_CREATE));
  const PropertyList dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (!lcpl.valid() || !dcpl.valid() || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0 ||
      H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER) < 0) {
    throw std::runtime_error("cannot create property lists");
  }
  Dataspace space;
  if (scalar) {
    space = Dataspace(H5Screate(H5S_SCALAR));
  } else if (count == 0 && std::is_same_v<T, char>) {
    space = Dataspace(H5Screate(H5S_NULL));
  } else {
    const hsize_t dims[1] = {static_cast<hsize_t>(transfer.slice ? transfer.total : count)};
    space = Dataspace(H5Screate_simple(1, dims, nullptr));
  }
  if (!space.valid()) throw std::runtime_error("cannot create dataspace");
  const Dataset ds(
      H5Dcreate2(file, name.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!ds.valid()) throw std::runtime_error("cannot create the dataset");
  if (!transfer.collective) {
    if (count > 0 && H5Dwrite(ds.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
      throw std::runtime_error("cannot write the data");
  } else if (transfer.slice ? transfer.total > 0 : count > 0) {  // all processes alike
#if defined(LPM_PARALLEL_HDF5)
    // Process 0's values are stored: its checksum goes with them (a process's own clock, say,
    // makes its wall times differ).
    if (!transfer.slice) MPI_Bcast(&checksum, 1, MPI_UINT64_T, 0, transfer.comm);
    // Every process takes part in the collective write: with its slice, or with process 0's
    // values (the others select nothing).
    const PropertyList dxpl(H5Pcreate(H5P_DATASET_XFER));
    if (!dxpl.valid() || H5Pset_dxpl_mpio(dxpl.get(), H5FD_MPIO_COLLECTIVE) < 0)
      throw std::runtime_error("cannot create the transfer properties");
    const Dataspace file_space(H5Dget_space(ds.get()));
    const hsize_t mem_dims[1] = {std::max<hsize_t>(static_cast<hsize_t>(count), 1)};
    const Dataspace memory_space(scalar ? H5Screate(H5S_SCALAR)
                                        : H5Screate_simple(1, mem_dims, nullptr));
    if (!file_space.valid() || !memory_space.valid())
      throw std::runtime_error("cannot create dataspace");
    const bool writes = transfer.slice ? count > 0 : transfer.rank == 0;
    if (!writes) {
      H5Sselect_none(file_space.get());
      H5Sselect_none(memory_space.get());
    } else if (transfer.slice) {
      const hsize_t start[1] = {static_cast<hsize_t>(transfer.offset)};
      const hsize_t length[1] = {static_cast<hsize_t>(count)};
      if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, length, nullptr) <
          0)
        throw std::runtime_error("cannot select the slice");
    }
    if (H5Dwrite(ds.get(), memory_type, memory_space.get(), file_space.get(), dxpl.get(), data) < 0)
      throw std::runtime_error("cannot write the data");
#else
    throw std::logic_error("a collective write needs parallel HDF5");
#endif
  }
  write_attribute(ds.get(), kChecksumAttribute, H5T_STD_U64LE, H5T_NATIVE_UINT64, &checksum);
}

}  // namespace

H5Writer::H5Writer(std::filesystem::path target) : target_(std::move(target)) {
  const ErrorSilencer silence;
  if (target_.empty()) throw RunError("cannot write an archive: empty file name");
  std::error_code ec;
  if (std::filesystem::is_directory(target_, ec)) {
    throw RunError("cannot write archive " + quoted(target_) + ": it is a directory");
  }
  temporary_ = temporary_path_for(target_);
  const PropertyList fapl = file_access_properties();
  if (!fapl.valid()) throw RunError(with_reason("cannot write archive " + quoted(target_)));
  file_ = H5Fcreate(temporary_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (file_ < 0) {
    file_ = -1;
    throw RunError(with_reason("cannot create archive " + quoted(target_) + " (temporary " +
                               quoted(temporary_) + ")"));
  }
  owns_temporary_ = true;
}

#if defined(LPM_PARALLEL_HDF5)
H5Writer::H5Writer(std::filesystem::path target, MPI_Comm comm)
    : target_(std::move(target)), comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  agreed(
      [&] {
        if (target_.empty()) throw RunError("cannot write an archive: empty file name");
        std::error_code ec;
        if (std::filesystem::is_directory(target_, ec))
          throw RunError("cannot write archive " + quoted(target_) + ": it is a directory");
      },
      "check the archive's name");
  // One temporary for all: process 0's name (it carries process 0's id).
  std::string name = rank_ == 0 ? temporary_path_for(target_).string() : std::string();
  int length = static_cast<int>(name.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, comm_);
  name.resize(static_cast<std::size_t>(length));
  MPI_Bcast(name.data(), length, MPI_CHAR, 0, comm_);
  temporary_ = name;
  agreed(
      [&] {
        const ErrorSilencer silence;
        const PropertyList fapl = file_access_properties();
        if (!fapl.valid() || H5Pset_fapl_mpio(fapl.get(), comm_, MPI_INFO_NULL) < 0)
          throw RunError(with_reason("cannot write archive " + quoted(target_)));
        file_ = H5Fcreate(temporary_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
        if (file_ < 0) {
          file_ = -1;
          throw RunError(with_reason("cannot create archive " + quoted(target_) + " (temporary " +
                                     quoted(temporary_) + ")"));
        }
      },
      "create archive " + quoted(target_));
  owns_temporary_ = rank_ == 0;
}
#endif

void H5Writer::agreed(const std::function<void()>& work, const std::string& what) {
#if defined(LPM_PARALLEL_HDF5)
  if (comm_ != MPI_COMM_NULL) {
    std::string error;
    try {
      work();
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "unknown error";
    }
    int failed = error.empty() ? 0 : 1, any = 0;
    MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, comm_);
    if (any != 0)
      throw RunError(error.empty()
                         ? "archive " + quoted(target_) + ": another process failed to " + what
                         : error);
    return;
  }
#else
  (void)what;
#endif
  work();
}

H5Writer::~H5Writer() {
  abandon();
}

H5Writer::H5Writer(H5Writer&& other) noexcept
    : target_(std::move(other.target_)),
      temporary_(std::move(other.temporary_)),
      file_(std::exchange(other.file_, -1)),
      committed_(other.committed_),
      owns_temporary_(std::exchange(other.owns_temporary_, false))
#if defined(LPM_PARALLEL_HDF5)
      ,
      comm_(other.comm_),
      rank_(other.rank_)
#endif
{
}

H5Writer& H5Writer::operator=(H5Writer&& other) noexcept {
  if (this != &other) {
    abandon();
    target_ = std::move(other.target_);
    temporary_ = std::move(other.temporary_);
    file_ = std::exchange(other.file_, -1);
    committed_ = other.committed_;
    owns_temporary_ = std::exchange(other.owns_temporary_, false);
#if defined(LPM_PARALLEL_HDF5)
    comm_ = other.comm_;
    rank_ = other.rank_;
#endif
  }
  return *this;
}

void H5Writer::abandon() noexcept {
  if (file_ >= 0) {
    const ErrorSilencer silence;
    H5Fclose(file_);
    file_ = -1;
  }
  if (owns_temporary_ && !committed_) {
    std::error_code ec;
    std::filesystem::remove(temporary_, ec);
  }
  owns_temporary_ = false;
}

void H5Writer::require_open(const std::string& what) const {
  if (file_ < 0) {
    throw std::logic_error(
        "H5Writer for " + quoted(target_) + ": cannot " + what +
        (committed_ ? " after commit()" : " (the writer was moved from or failed)"));
  }
}

namespace {

template <class T>
void put_array(hid_t file, const std::filesystem::path& target, const std::string& name,
               std::span<const T> values, bool scalar, const Transfer& transfer,
               std::uint64_t checksum) {
  const ErrorSilencer silence;
  try {
    write_dataset(file, name, values.data(), values.size(), scalar, TypeInfo<T>::file(),
                  TypeInfo<T>::memory(), checksum, transfer);
  } catch (const std::runtime_error& e) {
    throw RunError(with_reason("cannot write dataset '" + name + "' to archive " + quoted(target) +
                               ": " + e.what()));
  }
}

}  // namespace

#if defined(LPM_PARALLEL_HDF5)
#define LPM_H5_TRANSFER                               \
  Transfer {                                          \
    comm_ != MPI_COMM_NULL, rank_, false, 0, 0, comm_ \
  }
#else
#define LPM_H5_TRANSFER \
  Transfer {}
#endif

#define LPM_H5_PUT(T)                                                                           \
  void H5Writer::put(const std::string& name, std::span<const T> values) {                      \
    require_open("put '" + name + "'");                                                         \
    agreed(                                                                                     \
        [&] {                                                                                   \
          put_array(file_, target_, name, values, false, LPM_H5_TRANSFER, checksum_le(values)); \
        },                                                                                      \
        "write '" + name + "'");                                                                \
  }
LPM_H5_PUT(double)
LPM_H5_PUT(std::int64_t)
LPM_H5_PUT(std::int32_t)
LPM_H5_PUT(std::uint8_t)
LPM_H5_PUT(std::uint64_t)
#undef LPM_H5_PUT

void H5Writer::put_scalar(const std::string& name, double value) {
  require_open("put '" + name + "'");
  const std::span<const double> values(&value, 1);
  agreed(
      [&] { put_array(file_, target_, name, values, true, LPM_H5_TRANSFER, checksum_le(values)); },
      "write '" + name + "'");
}
void H5Writer::put_scalar(const std::string& name, std::int64_t value) {
  require_open("put '" + name + "'");
  const std::span<const std::int64_t> values(&value, 1);
  agreed(
      [&] { put_array(file_, target_, name, values, true, LPM_H5_TRANSFER, checksum_le(values)); },
      "write '" + name + "'");
}

#if defined(LPM_PARALLEL_HDF5)
void H5Writer::put_part(const std::string& name, std::span<const double> part, std::uint64_t offset,
                        std::uint64_t total, std::uint64_t checksum) {
  require_open("put '" + name + "'");
  agreed(
      [&] {
        put_array(file_, target_, name, part, false,
                  Transfer{comm_ != MPI_COMM_NULL, rank_, true, offset, total, comm_}, checksum);
      },
      "write '" + name + "'");
}
void H5Writer::put_part(const std::string& name, std::span<const std::uint8_t> part,
                        std::uint64_t offset, std::uint64_t total, std::uint64_t checksum) {
  require_open("put '" + name + "'");
  agreed(
      [&] {
        put_array(file_, target_, name, part, false,
                  Transfer{comm_ != MPI_COMM_NULL, rank_, true, offset, total, comm_}, checksum);
      },
      "write '" + name + "'");
}
#endif

void H5Writer::put_string(const std::string& name, const std::string& value) {
  require_open("put '" + name + "'");
  agreed([&] { write_string(name, value); }, "write '" + name + "'");
}

void H5Writer::write_string(const std::string& name, const std::string& value) {
  const ErrorSilencer silence;
  try {
    if (value.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw std::runtime_error("strings are limited to 4 GiB");
    }
    const Datatype type = fixed_string_type(value.size());
    if (!type.valid()) throw std::runtime_error("cannot create the string type");
    write_dataset(file_, name, value.data(), value.size(), !value.empty(), type.get(), type.get(),
                  xxh64(value.data(), value.size()), LPM_H5_TRANSFER);
  } catch (const std::runtime_error& e) {
    throw RunError(with_reason("cannot write dataset '" + name + "' to archive " + quoted(target_) +
                               ": " + e.what()));
  }
}

void H5Writer::commit() {
  require_open("commit");
  const ErrorSilencer silence;
  agreed(
      [&] {
        try {
          const Datatype marker_type = fixed_string_type(std::strlen(kFormatMarker));
          if (!marker_type.valid()) throw std::runtime_error("cannot create the string type");
          write_attribute(file_, kFormatAttribute, marker_type.get(), marker_type.get(),
                          kFormatMarker);
          const std::int64_t version = kArchiveFormatVersion;
          write_attribute(file_, kFormatVersionAttribute, H5T_STD_I64LE, H5T_NATIVE_INT64,
                          &version);
          if (H5Fflush(file_, H5F_SCOPE_LOCAL) < 0)
            throw std::runtime_error("flush failed (disk full?)");
        } catch (const std::runtime_error& e) {
          throw RunError(with_reason("cannot finish archive " + quoted(target_) + ": " + e.what()));
        }
      },
      "finish the archive");
  agreed(
      [&] {
        const herr_t closed = H5Fclose(std::exchange(file_, -1));  // collective when distributed
        if (closed < 0)
          throw RunError(
              with_reason("cannot close archive " + quoted(temporary_) + " (disk full?)"));
      },
      "close the archive");
  bool renames = true;  // a distributed archive: process 0, once every process closed it
#if defined(LPM_PARALLEL_HDF5)
  renames = comm_ == MPI_COMM_NULL || rank_ == 0;
#endif
  agreed(
      [&] {
        if (renames) commit_file(temporary_, target_);  // fsync + atomic rename; RunError
      },
      "rename the archive");
  committed_ = true;
  owns_temporary_ = false;
}

// ---------------------------------------------------------------------------------------------
// H5Reader

H5Reader::H5Reader(const std::filesystem::path& path) : path_(path) {
  const ErrorSilencer silence;
  std::error_code ec;
  const auto status = std::filesystem::status(path_, ec);
  if (!std::filesystem::exists(status)) throw InputError(quoted(path_) + " does not exist");
  if (std::filesystem::is_directory(status))
    throw InputError(quoted(path_) + " is a directory, not an archive");
  if (!std::ifstream(path_, std::ios::binary)) {
    throw InputError(quoted(path_) + " cannot be read: " + std::strerror(errno));
  }
  file_size_ = std::filesystem::file_size(path_, ec);
  if (ec) throw InputError(quoted(path_) + " cannot be read: " + ec.message());

  const htri_t is_hdf5 = H5Fis_hdf5(path_.c_str());
  if (is_hdf5 <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(quoted(path_) + " is not an HDF5 file");
  }
  const PropertyList fapl = file_access_properties();
  file_ = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, fapl.valid() ? fapl.get() : H5P_DEFAULT);
  if (file_ < 0) {
    file_ = -1;
    throw InputError(with_reason(quoted(path_) + " is truncated or damaged"));
  }
  try {
    const std::string not_ours = quoted(path_) + " is not an lpm-dr checkpoint";
    if (H5Aexists(file_, kFormatAttribute) <= 0 || H5Aexists(file_, kFormatVersionAttribute) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      throw InputError(not_ours + " (no format marker)");
    }
    const Attribute marker(H5Aopen(file_, kFormatAttribute, H5P_DEFAULT));
    const Datatype marker_type(marker.valid() ? H5Aget_type(marker.get()) : H5I_INVALID_HID);
    if (!marker_type.valid())
      throw InputError(with_reason(quoted(path_) + " is truncated or damaged"));
    if (H5Tget_class(marker_type.get()) != H5T_STRING ||
        H5Tis_variable_str(marker_type.get()) != 0 || H5Tget_size(marker_type.get()) > 256) {
      throw InputError(not_ours + " (unexpected format marker)");
    }
    std::string text(H5Tget_size(marker_type.get()), '\0');
    if (H5Aread(marker.get(), marker_type.get(), text.data()) < 0) {
      throw InputError(with_reason(quoted(path_) + " is truncated or damaged"));
    }
    text.erase(std::find(text.begin(), text.end(), '\0'), text.end());
    if (text != kFormatMarker) throw InputError(not_ours + " (format marker is '" + text + "')");

    const Attribute version(H5Aopen(file_, kFormatVersionAttribute, H5P_DEFAULT));
    const Datatype version_type(version.valid() ? H5Aget_type(version.get()) : H5I_INVALID_HID);
    if (!version_type.valid())
      throw InputError(with_reason(quoted(path_) + " is truncated or damaged"));
    if (H5Tget_class(version_type.get()) != H5T_INTEGER)
      throw InputError(not_ours + " (unexpected format version)");
    if (H5Aread(version.get(), H5T_NATIVE_INT64, &format_version_) < 0) {
      throw InputError(with_reason(quoted(path_) + " is truncated or damaged"));
    }
    if (format_version_ < 1 || format_version_ > kArchiveFormatVersion) {
      throw InputError(
          quoted(path_) + " has archive format version " + std::to_string(format_version_) +
          "; this lpm-dr reads versions 1 to " + std::to_string(kArchiveFormatVersion) +
          (format_version_ > kArchiveFormatVersion ? " (written by a newer lpm-dr?)" : ""));
    }
  } catch (...) {
    H5Fclose(std::exchange(file_, -1));
    throw;
  }
}

H5Reader::~H5Reader() {
  if (file_ >= 0) {
    const ErrorSilencer silence;
    H5Fclose(file_);
  }
}

H5Reader::H5Reader(H5Reader&& other) noexcept
    : path_(std::move(other.path_)),
      file_(std::exchange(other.file_, -1)),
      file_size_(other.file_size_),
      format_version_(other.format_version_) {}

H5Reader& H5Reader::operator=(H5Reader&& other) noexcept {
  if (this != &other) {
    if (file_ >= 0) {
      const ErrorSilencer silence;
      H5Fclose(file_);
    }
    path_ = std::move(other.path_);
    file_ = std::exchange(other.file_, -1);
    file_size_ = other.file_size_;
    format_version_ = other.format_version_;
  }
  return *this;
}

bool H5Reader::has(const std::string& name) const {
  if (file_ < 0) return false;
  const ErrorSilencer silence;
  return is_dataset(file_, name);
}

namespace {

herr_t collect_dataset(hid_t group, const char* name, const H5L_info_t* info, void* out) {
  if (info == nullptr || info->type != H5L_TYPE_HARD) return 0;
  const Object object(H5Oopen(group, name, H5P_DEFAULT));
  if (object.valid() && H5Iget_type(object.get()) == H5I_DATASET) {
    static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  }
  return 0;
}

}  // namespace

std::vector<std::string> H5Reader::names() const {
  std::vector<std::string> result;
  if (file_ < 0) return result;
  const ErrorSilencer silence;
  if (H5Lvisit(file_, H5_INDEX_NAME, H5_ITER_INC, collect_dataset, &result) < 0) {
    throw InputError(
        with_reason(quoted(path_) + " is truncated or damaged (cannot list its contents)"));
  }
  std::sort(result.begin(), result.end());
  return result;
}

namespace {

void require_reader_open(std::int64_t file, const std::filesystem::path& path) {
  if (file < 0) throw std::logic_error("H5Reader for " + quoted(path) + " was moved from");
}

}  // namespace

#define LPM_H5_GETTERS(suffix, T)                                                            \
  std::vector<T> H5Reader::get_##suffix(const std::string& name) const {                     \
    require_reader_open(file_, path_);                                                       \
    return ReadContext{path_, file_, file_size_}.read_array<T>(name, std::nullopt);          \
  }                                                                                          \
  std::vector<T> H5Reader::get_##suffix(const std::string& name, std::size_t expected_count) \
      const {                                                                                \
    require_reader_open(file_, path_);                                                       \
    return ReadContext{path_, file_, file_size_}.read_array<T>(name, expected_count);        \
  }

LPM_H5_GETTERS(f64, double)
LPM_H5_GETTERS(i64, std::int64_t)
LPM_H5_GETTERS(i32, std::int32_t)
LPM_H5_GETTERS(u8, std::uint8_t)
LPM_H5_GETTERS(u64, std::uint64_t)
#undef LPM_H5_GETTERS

std::vector<double> H5Reader::get_f64_part(const std::string& name, std::size_t offset,
                                           std::size_t count, std::size_t expected_total) const {
  require_reader_open(file_, path_);
  return ReadContext{path_, file_, file_size_}.read_slice<double>(name, offset, count,
                                                                  expected_total);
}

std::vector<std::uint8_t> H5Reader::get_u8_part(const std::string& name, std::size_t offset,
                                                std::size_t count,
                                                std::size_t expected_total) const {
  require_reader_open(file_, path_);
  return ReadContext{path_, file_, file_size_}.read_slice<std::uint8_t>(name, offset, count,
                                                                        expected_total);
}

std::uint64_t H5Reader::stored_checksum(const std::string& name) const {
  require_reader_open(file_, path_);
  return ReadContext{path_, file_, file_size_}.checksum_of(name);
}

std::string H5Reader::get_string(const std::string& name) const {
  require_reader_open(file_, path_);
  return ReadContext{path_, file_, file_size_}.read_string(name);
}

double H5Reader::scalar_f64(const std::string& name) const {
  return get_f64(name, 1).front();
}
std::int64_t H5Reader::scalar_i64(const std::string& name) const {
  return get_i64(name, 1).front();
}

}  // namespace lpm::output
