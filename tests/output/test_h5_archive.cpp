#include "lpm/output/h5_archive.hpp"

#include <doctest/doctest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lpm/core/error.hpp"
#include "lpm/output/atomic_file.hpp"

namespace fs = std::filesystem;
using lpm::InputError;
using lpm::output::H5Reader;
using lpm::output::H5Writer;

namespace {

/// A fresh directory under the system temporary directory, removed with its contents.
class Scratch {
 public:
  Scratch() {
    std::string pattern = (fs::temp_directory_path() / "lpm_h5_archive_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = pattern;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  [[nodiscard]] fs::path operator/(const std::string& name) const { return dir_ / name; }
  [[nodiscard]] std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  fs::path dir_;
};

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Doubles with a distinctive (pseudo-random, finite) bit pattern.
std::vector<double> pattern_doubles(std::size_t n, std::uint64_t seed) {
  std::vector<double> v(n);
  for (auto& x : v) x = static_cast<double>(splitmix64(seed) >> 11) * 0x1.0p-53 - 0.5;
  return v;
}

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("unexpected exception type: ") + e.what();
  }
  return "no exception";
}

void write_small_archive(const fs::path& target) {
  H5Writer w(target);
  w.put("state/u", std::vector<double>{1.0, -2.5, 3.25});
  w.put("state/broken", std::vector<std::uint8_t>{0, 1, 1, 0});
  w.put_string("meta/version", "0.1.0");
  w.put_scalar("meta/step", std::int64_t{42});
  w.commit();
}

/// A valid HDF5 file written with raw HDF5 calls, optionally with a (possibly wrong) marker.
void write_foreign_hdf5(const fs::path& p, const char* marker, std::int64_t version) {
  const hid_t file = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(file >= 0);
  const hsize_t dims[1] = {3};
  const hid_t space = H5Screate_simple(1, dims, nullptr);
  const hid_t ds =
      H5Dcreate2(file, "u", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const double data[3] = {1, 2, 3};
  REQUIRE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0);
  H5Dclose(ds);
  if (marker != nullptr) {
    const hid_t scalar = H5Screate(H5S_SCALAR);
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, std::strlen(marker));
    const hid_t a = H5Acreate2(file, "lpm_format", type, scalar, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(H5Awrite(a, type, marker) >= 0);
    H5Aclose(a);
    const hid_t b =
        H5Acreate2(file, "lpm_format_version", H5T_STD_I64LE, scalar, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(H5Awrite(b, H5T_NATIVE_INT64, &version) >= 0);
    H5Aclose(b);
    H5Tclose(type);
    H5Sclose(scalar);
  }
  H5Sclose(space);
  H5Fclose(file);
}

}  // namespace

TEST_CASE("xxh64 matches the reference implementation") {
  using lpm::output::xxh64;
  CHECK(xxh64("", 0) == 0xEF46DB3751D8E999ULL);
  CHECK(xxh64("a", 1) == 0xD24EC4F1A98C6E5BULL);
  CHECK(xxh64("abc", 3) == 0x44BC2CF5AD770999ULL);
  const std::string s = "Nobody inspects the spammish repetition";
  CHECK(xxh64(s.data(), s.size()) == 0xFBCEA83C8A378BF1ULL);

  // Reference values from libxxhash 0.8.1 (XXH64) for every code path: tails of 1/4/8 bytes,
  // exactly one stripe, several stripes, and a non-zero seed.
  std::vector<unsigned char> b(1000);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<unsigned char>(i * 7 + 1);
  const std::pair<std::size_t, std::uint64_t> expected[] = {
      {8, 0xC6F1803A5E0B3222ULL},  {12, 0x9178B724DCE384C0ULL}, {31, 0x6AB1C40E29F50073ULL},
      {32, 0x5A0756FBE9ECD3D1ULL}, {33, 0xDC50CDC37BB9C183ULL}, {63, 0x10DD94885C71894AULL},
      {64, 0x90083DA9CDB9D795ULL}, {99, 0xFBDC7A2ECD5229D2ULL}, {1000, 0x6BE03ACBF959C413ULL}};
  for (const auto& [n, h] : expected) {
    CAPTURE(n);
    CHECK(xxh64(b.data(), n) == h);
  }
  CHECK(xxh64(b.data(), b.size(), 0x1234567890ABCDEFULL) == 0xAFA27DF32DB7420AULL);
}

TEST_CASE("every type round-trips bit for bit") {
  const Scratch dir;
  const fs::path target = dir / "all.h5";

  const std::vector<double> f64 = {
      0.0,
      -0.0,
      1.0 / 3.0,
      std::numeric_limits<double>::infinity(),
      -std::numeric_limits<double>::infinity(),
      std::numeric_limits<double>::denorm_min(),
      std::numeric_limits<double>::max(),
      std::numeric_limits<double>::lowest(),
      std::bit_cast<double>(std::uint64_t{0x7FF8DEADBEEF0001ULL}),  // quiet NaN, payload
      std::bit_cast<double>(std::uint64_t{0xFFF0000000000001ULL}),  // negative signalling NaN
      std::bit_cast<double>(std::uint64_t{0x7FFFFFFFFFFFFFFFULL})};
  const std::vector<std::int64_t> i64 = {0, -1, std::numeric_limits<std::int64_t>::min(),
                                         std::numeric_limits<std::int64_t>::max(), 1234567890123LL};
  const std::vector<std::int32_t> i32 = {0, -1, std::numeric_limits<std::int32_t>::min(),
                                         std::numeric_limits<std::int32_t>::max()};
  std::vector<std::uint8_t> u8(256);
  for (std::size_t i = 0; i < u8.size(); ++i) u8[i] = static_cast<std::uint8_t>(i);
  const std::vector<std::uint64_t> u64 = {0, 1, std::numeric_limits<std::uint64_t>::max(),
                                          0x8000000000000000ULL};

  std::string bytes;
  for (int i = 0; i < 256; ++i) bytes.push_back(static_cast<char>(i));
  bytes += std::string("\0\0tail with trailing NULs\0\0", 27);
  const std::string csv = "step,time,energy\n0,0,0\n1,0.001,1.5e-9\n";
  std::string big_text;
  for (int i = 0; i < 100000; ++i) big_text += std::to_string(i) + ",0.5,1e-3\n";

  {
    H5Writer w(target);
    w.put("f64", f64);
    w.put("state/i64", i64);
    w.put("state/deep/nested/i32", i32);
    w.put("state/u8", u8);
    w.put("u64", u64);
    w.put_string("meta/bytes", bytes);
    w.put_string("meta/history_csv", csv);
    w.put_string("meta/big_text", big_text);
    w.put_string("meta/one_nul", std::string(1, '\0'));
    w.put_scalar("meta/time", -0.0);
    w.put_scalar("meta/step", std::int64_t{-7});
    w.put_scalar("meta/nan", std::bit_cast<double>(std::uint64_t{0x7FF4000000000123ULL}));
    w.commit();
    CHECK(w.committed());
  }

  const H5Reader r(target);
  CHECK(r.format_version() == lpm::output::kArchiveFormatVersion);
  CHECK(bitwise_equal(r.get_f64("f64"), f64));
  CHECK(bitwise_equal(r.get_f64("f64", f64.size()), f64));
  CHECK(r.get_i64("state/i64") == i64);
  CHECK(r.get_i32("state/deep/nested/i32") == i32);
  CHECK(r.get_u8("state/u8") == u8);
  CHECK(r.get_u64("u64") == u64);
  CHECK(r.get_string("meta/bytes") == bytes);
  CHECK(r.get_string("meta/history_csv") == csv);
  CHECK(r.get_string("meta/big_text") == big_text);
  CHECK(r.get_string("meta/one_nul") == std::string(1, '\0'));
  CHECK(std::bit_cast<std::uint64_t>(r.scalar_f64("meta/time")) ==
        std::bit_cast<std::uint64_t>(-0.0));
  CHECK(r.scalar_i64("meta/step") == -7);
  CHECK(std::bit_cast<std::uint64_t>(r.scalar_f64("meta/nan")) == 0x7FF4000000000123ULL);
  CHECK(r.get_f64("meta/time").size() == 1);  // scalars read as one-element arrays too

  CHECK(r.has("f64"));
  CHECK(r.has("state/deep/nested/i32"));
  CHECK_FALSE(r.has("state"));  // a group, not a dataset
  CHECK_FALSE(r.has("state/deep"));
  CHECK_FALSE(r.has("nope"));
  CHECK_FALSE(r.has("f64/child"));
  CHECK_FALSE(r.has(""));
  CHECK_FALSE(r.has("/f64"));
  CHECK_FALSE(r.has("state//i64"));
  CHECK(r.names() == std::vector<std::string>{"f64", "meta/big_text", "meta/bytes",
                                              "meta/history_csv", "meta/nan", "meta/one_nul",
                                              "meta/step", "meta/time", "state/deep/nested/i32",
                                              "state/i64", "state/u8", "u64"});
}

TEST_CASE("empty arrays and the empty string round-trip") {
  const Scratch dir;
  const fs::path target = dir / "empty.h5";
  {
    H5Writer w(target);
    w.put("f64", std::vector<double>{});
    w.put("i64", std::vector<std::int64_t>{});
    w.put("i32", std::vector<std::int32_t>{});
    w.put("u8", std::vector<std::uint8_t>{});
    w.put("u64", std::vector<std::uint64_t>{});
    w.put_string("s", "");
    w.commit();
  }
  const H5Reader r(target);
  CHECK(r.get_f64("f64").empty());
  CHECK(r.get_f64("f64", 0).empty());
  CHECK(r.get_i64("i64").empty());
  CHECK(r.get_i32("i32").empty());
  CHECK(r.get_u8("u8").empty());
  CHECK(r.get_u64("u64").empty());
  CHECK(r.get_string("s").empty());
  CHECK(r.has("s"));
}

TEST_CASE("reading the wrong thing is an InputError naming file and dataset") {
  const Scratch dir;
  const fs::path target = dir / "x.h5";
  write_small_archive(target);
  const H5Reader r(target);
  const std::string file = "'" + target.string() + "'";

  std::string msg = message_of([&] { (void)r.get_f64("state/v"); });
  CHECK(msg == file + ": dataset 'state/v' is missing");
  msg = message_of([&] { (void)r.get_f64("state/u/x"); });
  CHECK(msg.find("is missing") != std::string::npos);
  msg = message_of([&] { (void)r.get_i64("state/u"); });
  CHECK(msg == file + ": dataset 'state/u' holds float64 values, expected int64 values");
  msg = message_of([&] { (void)r.get_i32("state/broken"); });
  CHECK(msg == file + ": dataset 'state/broken' holds uint8 values, expected int32 values");
  msg = message_of([&] { (void)r.get_string("state/u"); });
  CHECK(msg.find("expected a fixed-length string") != std::string::npos);
  msg = message_of([&] { (void)r.get_u8("meta/version"); });
  CHECK(msg.find("holds a string, expected uint8") != std::string::npos);
  msg = message_of([&] { (void)r.get_f64("state/u", 4); });
  CHECK(msg == file + ": dataset 'state/u' has 3 values, expected 4");
  msg = message_of([&] { (void)r.scalar_f64("state/u"); });
  CHECK(msg == file + ": dataset 'state/u' has 3 values, expected 1");
  msg = message_of([&] { (void)r.get_f64("state"); });
  CHECK(msg == file + ": dataset 'state' is missing");
  CHECK(r.scalar_i64("meta/step") == 42);
  CHECK(r.get_string("meta/version") == "0.1.0");
}

TEST_CASE("writer misuse is reported") {
  const Scratch dir;
  H5Writer w(dir / "m.h5");
  w.put("a/b", std::vector<double>{1.0});
  CHECK_THROWS_AS(w.put("a/b", std::vector<double>{2.0}), std::invalid_argument);
  CHECK_THROWS_AS(w.put_string("a/b", "x"), std::invalid_argument);
  CHECK_THROWS_AS(w.put("a/b/c", std::vector<double>{2.0}), std::invalid_argument);
  CHECK_THROWS_AS(w.put("", std::vector<double>{}), std::invalid_argument);
  CHECK_THROWS_AS(w.put("/abs", std::vector<double>{}), std::invalid_argument);
  CHECK_THROWS_AS(w.put("trailing/", std::vector<double>{}), std::invalid_argument);
  CHECK_THROWS_AS(w.put("a//b", std::vector<double>{}), std::invalid_argument);
  CHECK_THROWS_AS(w.put("a/./b", std::vector<double>{}), std::invalid_argument);
  w.put("a/c", std::vector<double>{3.0});  // still usable after rejected names
  w.commit();
  CHECK_THROWS_AS(w.put("z", std::vector<double>{}), std::logic_error);
  CHECK_THROWS_AS(w.commit(), std::logic_error);
  const H5Reader r(dir / "m.h5");
  CHECK(r.names() == std::vector<std::string>{"a/b", "a/c"});

  CHECK_THROWS_AS(H5Writer(dir / "no_such_dir" / "x.h5"), lpm::RunError);
  fs::create_directory(dir / "a_dir");
  CHECK_THROWS_AS(H5Writer(dir / "a_dir"), lpm::RunError);
}

TEST_CASE("commit replaces the target, an uncommitted writer leaves it untouched") {
  const Scratch dir;
  const fs::path target = dir / "ckpt.h5";

  SUBCASE("no previous target: nothing is created") {
    {
      H5Writer w(target);
      w.put("x", std::vector<double>{1, 2, 3});
      CHECK(fs::exists(w.temporary()));
    }
    CHECK(dir.entries().empty());
  }
  SUBCASE("previous target survives, temporary is removed") {
    write_small_archive(target);
    const std::string before = read_bytes(target);
    {
      H5Writer w(target);
      w.put("state/u", std::vector<double>{9, 9, 9, 9});
      CHECK(dir.entries().size() == 2);
    }
    CHECK(dir.entries() == std::vector<std::string>{"ckpt.h5"});
    CHECK(read_bytes(target) == before);
    CHECK(H5Reader(target).get_f64("state/u") == std::vector<double>{1.0, -2.5, 3.25});
  }
  SUBCASE("commit replaces the previous target") {
    write_small_archive(target);
    {
      H5Writer w(target);
      w.put("state/u", std::vector<double>{9, 9, 9, 9});
      w.commit();
    }
    CHECK(dir.entries() == std::vector<std::string>{"ckpt.h5"});
    const H5Reader r(target);
    CHECK(r.get_f64("state/u") == std::vector<double>{9, 9, 9, 9});
    CHECK_FALSE(r.has("meta/version"));
  }
  SUBCASE("a moved writer commits once and cleans up once") {
    H5Writer a(target);
    a.put("x", std::vector<double>{1});
    H5Writer b(std::move(a));
    CHECK_THROWS_AS(a.put("y", std::vector<double>{2}),
                    std::logic_error);  // NOLINT(bugprone-use-after-move)
    b.put("y", std::vector<double>{2});
    b.commit();
    CHECK(H5Reader(target).names() == std::vector<std::string>{"x", "y"});
  }
}

TEST_CASE("a truncated archive is an InputError") {
  const Scratch dir;
  const fs::path good = dir / "good.h5";
  {
    H5Writer w(good);
    w.put("state/u", pattern_doubles(100000, 1));
    w.put_string("meta/version", "0.1.0");
    w.commit();
  }
  const std::string bytes = read_bytes(good);
  const fs::path cut = dir / "x.h5";
  for (const std::size_t size : {bytes.size() / 2, bytes.size() / 4, bytes.size() - 1,
                                 std::size_t{4096}, std::size_t{100}, std::size_t{0}}) {
    CAPTURE(size);
    write_bytes(cut, bytes.substr(0, size));
    const std::string msg = message_of([&] { const H5Reader r(cut); });
    CHECK(msg.find("'" + cut.string() + "'") == 0);
    if (size == bytes.size() / 2) CHECK(msg.find("is truncated or damaged") != std::string::npos);
    CHECK((msg.find("is truncated or damaged") != std::string::npos ||
           msg.find("is not an HDF5 file") != std::string::npos));
  }
}

TEST_CASE("a flipped byte inside a payload is detected as corruption") {
  const Scratch dir;
  const fs::path target = dir / "x.h5";
  const std::vector<double> u = pattern_doubles(4096, 7);
  const std::string text = [] {
    std::string s;
    for (int i = 0; i < 200; ++i) s += "history-row-" + std::to_string(i) + ";";
    return s;
  }();
  {
    H5Writer w(target);
    w.put("state/u", u);
    w.put("state/v", pattern_doubles(16, 8));
    w.put_string("meta/history", text);
    w.commit();
  }
  const std::string pristine = read_bytes(target);
  const std::string file = "'" + target.string() + "'";

  // Locate the payload by its distinctive bytes.
  const std::string u_bytes(reinterpret_cast<const char*>(u.data()), u.size() * sizeof(double));
  const std::size_t u_at = pristine.find(u_bytes);
  REQUIRE(u_at != std::string::npos);
  CHECK(pristine.find(u_bytes, u_at + 1) == std::string::npos);
  const std::size_t text_at = pristine.find(text);
  REQUIRE(text_at != std::string::npos);

  SUBCASE("in a float64 array") {
    for (const std::size_t offset : {std::size_t{0}, u_bytes.size() / 2, u_bytes.size() - 1}) {
      std::string damaged = pristine;
      damaged[u_at + offset] = static_cast<char>(damaged[u_at + offset] ^ 0x01);
      write_bytes(target, damaged);
      const H5Reader r(target);  // metadata intact: opens fine
      CHECK(message_of([&] { (void)r.get_f64("state/u"); }) ==
            file + ": dataset 'state/u' is corrupted (checksum mismatch)");
      CHECK(r.get_f64("state/v").size() == 16);  // the other datasets are still readable
      CHECK(r.get_string("meta/history") == text);
    }
  }
  SUBCASE("in a string") {
    std::string damaged = pristine;
    damaged[text_at + 100] = static_cast<char>(damaged[text_at + 100] ^ 0x20);
    write_bytes(target, damaged);
    const H5Reader r(target);
    CHECK(message_of([&] { (void)r.get_string("meta/history"); }) ==
          file + ": dataset 'meta/history' is corrupted (checksum mismatch)");
    CHECK(bitwise_equal(r.get_f64("state/u"), u));
  }
}

TEST_CASE("files that are not lpm-dr archives are InputErrors") {
  const Scratch dir;
  const fs::path p = dir / "x.h5";
  const std::string file = "'" + p.string() + "'";

  SUBCASE("missing") {
    CHECK(message_of([&] { const H5Reader r(p); }) == file + " does not exist");
  }
  SUBCASE("directory") {
    fs::create_directory(p);
    CHECK(message_of([&] { const H5Reader r(p); }) == file + " is a directory, not an archive");
  }
  SUBCASE("random text") {
    std::string text;
    std::uint64_t seed = 3;
    for (int i = 0; i < 5000; ++i)
      text += "line " + std::to_string(splitmix64(seed)) + " of random text\n";
    write_bytes(p, text);
    CHECK(message_of([&] { const H5Reader r(p); }) == file + " is not an HDF5 file");
  }
  SUBCASE("empty file") {
    write_bytes(p, "");
    CHECK(message_of([&] { const H5Reader r(p); }) == file + " is not an HDF5 file");
  }
  SUBCASE("valid HDF5 without the marker") {
    write_foreign_hdf5(p, nullptr, 0);
    CHECK(message_of([&] { const H5Reader r(p); }) ==
          file + " is not an lpm-dr checkpoint (no format marker)");
  }
  SUBCASE("valid HDF5 with another marker") {
    write_foreign_hdf5(p, "something else", 1);
    CHECK(message_of([&] { const H5Reader r(p); }) ==
          file + " is not an lpm-dr checkpoint (format marker is 'something else')");
  }
  SUBCASE("marker of a future format version") {
    write_foreign_hdf5(p, "lpm-dr checkpoint", 99);
    const std::string msg = message_of([&] { const H5Reader r(p); });
    CHECK(msg.find(file + " has archive format version 99") == 0);
  }
  SUBCASE("marker but datasets without checksums") {
    write_foreign_hdf5(p, "lpm-dr checkpoint", 1);
    const H5Reader r(p);
    CHECK(message_of([&] { (void)r.get_f64("u"); }) ==
          file + ": dataset 'u' has no checksum (not written by lpm-dr?)");
  }
}

TEST_CASE("HDF5's automatic error printing is silenced only during the calls") {
  const Scratch dir;
  H5E_auto2_t before_func = nullptr;
  void* before_data = nullptr;
  REQUIRE(H5Eget_auto2(H5E_DEFAULT, &before_func, &before_data) >= 0);
  REQUIRE((before_func != nullptr));  // HDF5's default printer is installed

  write_bytes(dir / "text.h5", "not hdf5");
  CHECK_THROWS_AS(H5Reader(dir / "text.h5"), InputError);
  write_small_archive(dir / "ok.h5");
  const H5Reader r(dir / "ok.h5");
  CHECK_THROWS_AS((void)r.get_f64("nope/deeper"), InputError);
  CHECK_THROWS_AS(H5Writer(dir / "missing_dir" / "x.h5"), lpm::RunError);

  H5E_auto2_t after_func = nullptr;
  void* after_data = nullptr;
  REQUIRE(H5Eget_auto2(H5E_DEFAULT, &after_func, &after_data) >= 0);
  CHECK((after_func == before_func));
  CHECK((after_data == before_data));
}

TEST_CASE("a writer killed mid-write leaves the previous archive intact") {
  const Scratch dir;
  const fs::path target = dir / "ckpt.h5";
  const std::vector<double> u = pattern_doubles(10000, 11);
  {
    H5Writer w(target);
    w.put("state/u", u);
    w.put_string("meta/version", "good");
    w.commit();
  }
  const std::string before = read_bytes(target);

  bool parent_kills = false;
  SUBCASE("killed by another process") {
    parent_kills = true;
  }
  SUBCASE("killed by itself before commit") {
    parent_kills = false;
  }
  CAPTURE(parent_kills);

  int ready[2];
  REQUIRE(::pipe(ready) == 0);
  std::fflush(nullptr);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(ready[0]);
    try {
      H5Writer w(target);
      const std::vector<double> block = pattern_doubles(1 << 17, 99);  // 1 MiB
      for (int i = 0; i < 50; ++i) {                                   // 50 MiB in total
        w.put("state/block_" + std::to_string(i), block);
        if (i == 2) {
          const char c = 'w';
          if (::write(ready[1], &c, 1) != 1) ::_exit(4);
        }
        if (!parent_kills && i == 25) ::raise(SIGKILL);
      }
      ::raise(SIGKILL);  // never commit
    } catch (...) {
      ::_exit(3);
    }
    ::_exit(5);
  }
  ::close(ready[1]);
  char c = 0;
  const ssize_t got = ::read(ready[0], &c, 1);
  ::close(ready[0]);
  CHECK(got == 1);  // the child started writing
  if (parent_kills) {
    ::usleep(20000);
    ::kill(child, SIGKILL);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status));
  if (WIFSIGNALED(status)) CHECK(WTERMSIG(status) == SIGKILL);

  CHECK(read_bytes(target) == before);
  const H5Reader r(target);
  CHECK(bitwise_equal(r.get_f64("state/u"), u));
  CHECK(r.get_string("meta/version") == "good");
  CHECK_FALSE(r.has("state/block_0"));

  // The killed writer's temporary is left behind (nobody could clean it up), is recognisably a
  // temporary, and is never mistaken for a checkpoint: its marker is only written by commit().
  const fs::path orphan = target.string() + ".tmp." + std::to_string(child);
  CHECK(dir.entries() == std::vector<std::string>{"ckpt.h5", orphan.filename().string()});
  if (fs::exists(orphan)) CHECK_THROWS_AS(H5Reader{orphan}, InputError);
}

TEST_CASE("throughput of a 100 MB archive" * doctest::test_suite("long")) {
  const Scratch dir;
  const fs::path target = dir / "big.h5";
  constexpr std::size_t kBlocks = 10;
  constexpr std::size_t kPerBlock = 100'000'000 / sizeof(double) / kBlocks;  // 10 MB each
  std::vector<std::vector<double>> blocks;
  for (std::size_t b = 0; b < kBlocks; ++b) blocks.push_back(pattern_doubles(kPerBlock, b));

  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  {
    H5Writer w(target);
    for (std::size_t b = 0; b < kBlocks; ++b) w.put("state/block_" + std::to_string(b), blocks[b]);
    w.commit();
  }
  const auto t1 = clock::now();
  std::size_t read_values = 0;
  {
    const H5Reader r(target);
    for (std::size_t b = 0; b < kBlocks; ++b) {
      const auto v = r.get_f64("state/block_" + std::to_string(b), kPerBlock);
      read_values += v.size();
      CHECK(bitwise_equal(v, blocks[b]));
    }
  }
  const auto t2 = clock::now();
  // checksum alone, for reference
  std::uint64_t sink = 0;
  for (const auto& b : blocks) sink ^= lpm::output::xxh64(b.data(), b.size() * sizeof(double));
  const auto t3 = clock::now();

  const double mb = static_cast<double>(fs::file_size(target)) / 1e6;
  const auto seconds = [](auto d) { return std::chrono::duration<double>(d).count(); };
  MESSAGE("archive " << mb << " MB in " << target.parent_path().string() << ": write+commit(fsync) "
                     << seconds(t1 - t0) << " s (" << mb / seconds(t1 - t0)
                     << " MB/s), open+read+verify " << seconds(t2 - t1) << " s ("
                     << mb / seconds(t2 - t1) << " MB/s), xxh64 alone " << seconds(t3 - t2)
                     << " s [" << (sink & 1) << "]");
  CHECK(read_values == kBlocks * kPerBlock);
}

namespace {

// The processes of a distributed run simulated one after another: each call of
// fold_in_rank_order is one process's, in rank order, and the state it passes on is kept for the
// next. Nothing else of a collective is used by xxh64_in_rank_order.
class ProcessesInTurn final : public lpm::core::Collective {
 public:
  explicit ProcessesInTurn(int size) : size_(size) {}
  void become(int rank) { rank_ = rank; }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void exchange_ghosts(double*, int) const override { unused(); }
  void sum_blocks(const double*, std::size_t, int, double*) const override { unused(); }
  std::vector<double> gather_in_order(const std::vector<double>&) const override {
    unused();
    return {};
  }
  std::int64_t sum(std::int64_t) const override {
    unused();
    return 0;
  }
  double max(double) const override {
    unused();
    return 0;
  }
  void merge_ghost_flags(std::uint32_t*) const override { unused(); }
  std::vector<std::uint8_t> fold_in_rank_order(
      std::vector<std::uint8_t> state,
      const std::function<void(std::vector<std::uint8_t>&)>& step) const override {
    if (rank_ > 0) state = passed_;
    step(state);
    passed_ = state;
    return state;  // the last process's is what every process returns
  }

 private:
  [[noreturn]] static void unused() { throw std::logic_error("not used by the hash"); }
  int size_, rank_ = 0;
  mutable std::vector<std::uint8_t> passed_;
};

// The digests of `payloads` cut at `cuts` (per payload, P - 1 cut points) over P processes.
std::vector<std::uint64_t> hashed_in_parts(const std::vector<std::vector<std::uint8_t>>& payloads,
                                           const std::vector<std::vector<std::size_t>>& cuts) {
  const int processes = static_cast<int>(cuts.front().size()) + 1;
  ProcessesInTurn chain(processes);
  std::vector<std::uint64_t> digests;
  for (int r = 0; r < processes; ++r) {
    chain.become(r);
    std::vector<std::span<const std::uint8_t>> parts;
    for (std::size_t k = 0; k < payloads.size(); ++k) {
      const std::size_t begin = r == 0 ? 0 : cuts[k][static_cast<std::size_t>(r) - 1];
      const std::size_t end =
          r + 1 == processes ? payloads[k].size() : cuts[k][static_cast<std::size_t>(r)];
      parts.emplace_back(payloads[k].data() + begin, end - begin);
    }
    digests = lpm::output::xxh64_in_rank_order(&chain, parts);
  }
  return digests;
}

}  // namespace

TEST_CASE("xxh64_in_rank_order is the whole payload's XXH64 for any split over the processes") {
  std::vector<std::uint8_t> a(10007), b(777);
  for (std::size_t i = 0; i < a.size(); ++i)
    a[i] = static_cast<std::uint8_t>(i * 2654435761u >> 13);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i * 40503u >> 5);
  const std::uint64_t whole_a = lpm::output::xxh64(a.data(), a.size());
  const std::uint64_t whole_b = lpm::output::xxh64(b.data(), b.size());
  // No collective: the parts are the payloads.
  CHECK(lpm::output::xxh64_in_rank_order(nullptr, {a, b}) ==
        std::vector<std::uint64_t>{whole_a, whole_b});
  // 1, 2, 3 and 4 processes; cuts inside XXH64's 32-byte stripes, on them, and empty slices.
  for (const auto& cuts : std::vector<std::vector<std::vector<std::size_t>>>{
           {{}, {}},
           {{5000}, {0}},
           {{33, 4096}, {777, 777}},
           {{1, 1, 9999}, {100, 101, 500}},
       }) {
    CAPTURE(cuts.front().size() + 1);
    CHECK(hashed_in_parts({a, b}, cuts) == std::vector<std::uint64_t>{whole_a, whole_b});
  }
  // The order of the slices matters: the payload with two slices swapped hashes otherwise.
  std::vector<std::uint8_t> swapped(a.begin() + 5000, a.end());
  swapped.insert(swapped.end(), a.begin(), a.begin() + 5000);
  CHECK(lpm::output::xxh64(swapped.data(), swapped.size()) != whole_a);
}
