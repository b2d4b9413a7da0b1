#include "lpm/output/vtk.hpp"

#include <doctest/doctest.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "lpm/core/error.hpp"

namespace fs = std::filesystem;
using lpm::output::VtkPointArray;
using lpm::output::VtkSeries;
using lpm::output::VtkSnapshot;
using lpm::output::write_vtu;

namespace {

#ifdef LPM_SOURCE_DIR
const fs::path reader_script = fs::path(LPM_SOURCE_DIR) / "tests" / "output" / "read_vtu.py";
#else
const fs::path reader_script = fs::path(__FILE__).parent_path() / "read_vtu.py";
#endif

/// A fresh directory under the system temp dir, removed with everything in it at scope exit.
struct TempDir {
  fs::path path;
  TempDir() {
    static int counter = 0;
    path = fs::temp_directory_path() /
           ("lpm_test_vtk_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool python_has(const char* module) {
  const std::string command =
      std::string("/usr/bin/python3 -c 'import ") + module + "' >/dev/null 2>&1";
  return std::system(command.c_str()) == 0;
}

std::vector<std::string> available_readers() {
  std::vector<std::string> readers;
  if (python_has("vtk")) readers.emplace_back("vtk");
  if (python_has("meshio")) readers.emplace_back("meshio");
  return readers;
}

/// Run tests/output/read_vtu.py with `reader` on `file` against `expected`; returns its exit
/// status. `quiet` hides the checker's output (for checks that are meant to find a mismatch).
int run_reader(const std::string& reader, const fs::path& file, const nlohmann::json& expected,
               bool quiet = false) {
  const fs::path expected_path = fs::path(file).concat(".expected.json");
  {
    std::ofstream out(expected_path);
    out << expected.dump();
  }
  const std::string command = "/usr/bin/python3 '" + reader_script.string() + "' --reader " +
                              reader + " '" + file.string() + "' '" + expected_path.string() + "'" +
                              (quiet ? " >/dev/null 2>&1" : "");
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// One <DataArray> of a .vtu as found by the structural check.
struct ArrayBlock {
  std::string type, name;
  int components = 1;
  std::uint64_t offset = 0;
  std::uint64_t bytes = 0;   ///< from the block's UInt64 count
  std::size_t data_pos = 0;  ///< position of the block's first data byte in the file
};

std::string attribute(const std::string& tag, const std::string& key) {
  const std::string needle = " " + key + "=\"";
  const std::size_t begin = tag.find(needle);
  if (begin == std::string::npos) return {};
  const std::size_t value = begin + needle.size();
  return tag.substr(value, tag.find('"', value) - value);
}

/// Check the layout of a .vtu written by write_vtu without any VTK library: XML header, the raw
/// appended section, every DataArray's offset landing on a block whose UInt64 byte count chains
/// exactly to the end of the file. Returns the arrays in header order.
std::vector<ArrayBlock> check_structure(const std::string& file) {
  std::vector<ArrayBlock> arrays;
  const std::string prologue =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
      "byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n";
  REQUIRE(file.size() > prologue.size());
  CHECK(file.compare(0, prologue.size(), prologue) == 0);
  const std::string appended = "<AppendedData encoding=\"raw\">";
  const std::size_t appended_pos = file.find(appended);
  REQUIRE(appended_pos != std::string::npos);
  const std::size_t underscore = file.find('_', appended_pos + appended.size());
  REQUIRE(underscore != std::string::npos);
  for (std::size_t i = appended_pos + appended.size(); i < underscore; ++i)
    CHECK(std::isspace(static_cast<unsigned char>(file[i])) != 0);
  const std::size_t data_start = underscore + 1;

  const std::string header = file.substr(0, appended_pos);
  for (std::size_t pos = header.find("<DataArray"); pos != std::string::npos;
       pos = header.find("<DataArray", pos + 1)) {
    const std::string tag = header.substr(pos, header.find('>', pos) + 1 - pos);
    ArrayBlock block;
    block.type = attribute(tag, "type");
    block.name = attribute(tag, "Name");
    const std::string components = attribute(tag, "NumberOfComponents");
    block.components = components.empty() ? 1 : std::stoi(components);
    CHECK(attribute(tag, "format") == "appended");
    block.offset = std::stoull(attribute(tag, "offset"));
    arrays.push_back(block);
  }
  REQUIRE(arrays.size() >= 5);  // TimeValue, Points, connectivity, offsets, types

  // Blocks follow each other in header order: offset_k+1 = offset_k + 8 + bytes_k.
  std::uint64_t expected_offset = 0;
  for (auto& block : arrays) {
    CHECK_MESSAGE(block.offset == expected_offset, "array " << block.name);
    const std::size_t pos = data_start + block.offset;
    REQUIRE(pos + sizeof(std::uint64_t) <= file.size());
    std::memcpy(&block.bytes, file.data() + pos, sizeof block.bytes);
    block.data_pos = pos + sizeof(std::uint64_t);
    REQUIRE(block.data_pos + block.bytes <= file.size());
    expected_offset = block.offset + sizeof(std::uint64_t) + block.bytes;
  }
  // After the last block: only the closing tags, and the file ends there.
  CHECK(file.substr(data_start + expected_offset) == "\n  </AppendedData>\n</VTKFile>\n");
  return arrays;
}

const ArrayBlock& find(const std::vector<ArrayBlock>& arrays, const std::string& name) {
  for (const auto& a : arrays) {
    if (a.name == name) return a;
  }
  FAIL("no array named " << name);
  return arrays.front();
}

template <typename T>
std::vector<T> block_values(const std::string& file, const ArrayBlock& block) {
  REQUIRE(block.bytes % sizeof(T) == 0);
  std::vector<T> values(block.bytes / sizeof(T));
  if (!values.empty()) std::memcpy(values.data(), file.data() + block.data_pos, block.bytes);
  return values;
}

template <typename T>
void check_block_equals(const std::string& file, const ArrayBlock& block,
                        const std::vector<T>& expected) {
  const auto got = block_values<T>(file, block);
  REQUIRE(got.size() == expected.size());
  CHECK(std::memcmp(got.data(), expected.data(), got.size() * sizeof(T)) == 0);
}

/// A small snapshot whose values exercise every type, including awkward doubles.
struct SmallSnapshot {
  static constexpr std::size_t n = 5;
  std::vector<double> points, displacement, stress, tensor;
  std::vector<float> damage;
  std::vector<std::int32_t> broken, lines;
  std::vector<std::uint8_t> phase;
  double time = 0.1 + 0.2;

  SmallSnapshot() {
    for (std::size_t i = 0; i < n; ++i) {
      const double x = static_cast<double>(i);
      points.insert(points.end(), {x / 3.0, -x * 1e-7, std::sqrt(x + 2.0)});
      displacement.insert(displacement.end(), {1e-300 * (x + 1), -1e300 * x, std::exp(-x)});
      for (int c = 0; c < 6; ++c) stress.push_back(1e6 * std::sin(x + c) + 0.1);
      for (int c = 0; c < 9; ++c) tensor.push_back(static_cast<double>(c) - 4.0 + x / 7.0);
      damage.push_back(static_cast<float>(x / 11.0));
      broken.push_back(i == 2 ? std::numeric_limits<std::int32_t>::min()
                              : static_cast<std::int32_t>(i * 1000 - 1));
      phase.push_back(static_cast<std::uint8_t>(i == 4 ? 255 : i));
    }
    lines = {0, 1, 2, 4, 3, 4};
  }

  VtkSnapshot view() const {
    VtkSnapshot s;
    s.points = points;
    s.point_data = {
        {"displacement", 3, VtkPointArray::Type::Float64, displacement.data()},
        {"stress", 6, VtkPointArray::Type::Float64, stress.data()},
        {"deformation <gradient> & \"F\"", 9, VtkPointArray::Type::Float64, tensor.data()},
        {"damage", 1, VtkPointArray::Type::Float32, damage.data()},
        {"broken_bonds", 1, VtkPointArray::Type::Int32, broken.data()},
        {"phase", 1, VtkPointArray::Type::UInt8, phase.data()},
    };
    s.lines = lines;
    s.time = time;
    return s;
  }

  nlohmann::json expected() const {
    nlohmann::json j;
    j["num_points"] = n;
    j["time"] = time;
    j["points"] = points;
    j["lines"] = lines;
    auto& pd = j["point_data"];
    pd["displacement"] = {{"type", "Float64"}, {"components", 3}, {"values", displacement}};
    pd["stress"] = {{"type", "Float64"}, {"components", 6}, {"values", stress}};
    pd["deformation <gradient> & \"F\""] = {
        {"type", "Float64"}, {"components", 9}, {"values", tensor}};
    std::vector<double> damage_values(damage.begin(), damage.end());
    pd["damage"] = {{"type", "Float32"}, {"components", 1}, {"values", damage_values}};
    pd["broken_bonds"] = {{"type", "Int32"}, {"components", 1}, {"values", broken}};
    std::vector<int> phase_values(phase.begin(), phase.end());
    pd["phase"] = {{"type", "UInt8"}, {"components", 1}, {"values", phase_values}};
    return j;
  }
};

bool leftover_temporaries(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().filename().string().find(".tmp.") != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("vtk: a small snapshot has a consistent VTK XML layout and exact raw data") {
  TempDir dir;
  const SmallSnapshot s;
  const fs::path file = dir.path / "small.vtu";
  write_vtu(file, s.view());
  CHECK_FALSE(leftover_temporaries(dir.path));

  const std::string bytes = read_bytes(file);
  CHECK(bytes.find("<Piece NumberOfPoints=\"5\" NumberOfCells=\"8\">") != std::string::npos);
  CHECK(bytes.find("Name=\"deformation &lt;gradient&gt; &amp; &quot;F&quot;\"") !=
        std::string::npos);
  const auto arrays = check_structure(bytes);
  REQUIRE(arrays.size() == 11);  // TimeValue, 6 point arrays, Points, connectivity, offsets, types
  CHECK(arrays[0].name == "TimeValue");
  check_block_equals(bytes, arrays[0], std::vector<double>{s.time});
  CHECK(find(arrays, "Points").components == 3);
  check_block_equals(bytes, find(arrays, "Points"), s.points);
  CHECK(find(arrays, "displacement").type == "Float64");
  check_block_equals(bytes, find(arrays, "displacement"), s.displacement);
  CHECK(find(arrays, "stress").components == 6);
  check_block_equals(bytes, find(arrays, "stress"), s.stress);
  CHECK(arrays[3].components == 9);
  check_block_equals(bytes, arrays[3], s.tensor);
  CHECK(find(arrays, "damage").type == "Float32");
  check_block_equals(bytes, find(arrays, "damage"), s.damage);
  CHECK(find(arrays, "broken_bonds").type == "Int32");
  check_block_equals(bytes, find(arrays, "broken_bonds"), s.broken);
  CHECK(find(arrays, "phase").type == "UInt8");
  check_block_equals(bytes, find(arrays, "phase"), s.phase);
  CHECK(find(arrays, "connectivity").type == "Int64");
  check_block_equals(bytes, find(arrays, "connectivity"),
                     std::vector<std::int64_t>{0, 1, 2, 3, 4, 0, 1, 2, 4, 3, 4});
  check_block_equals(bytes, find(arrays, "offsets"),
                     std::vector<std::int64_t>{1, 2, 3, 4, 5, 7, 9, 11});
  check_block_equals(bytes, find(arrays, "types"),
                     std::vector<std::uint8_t>{1, 1, 1, 1, 1, 3, 3, 3});

  SUBCASE("rewriting the same path replaces the file") {
    VtkSnapshot again = s.view();
    again.lines = {};
    again.time = 2.0;
    write_vtu(file, again);
    const std::string rewritten = read_bytes(file);
    const auto arrays2 = check_structure(rewritten);
    check_block_equals(rewritten, arrays2[0], std::vector<double>{2.0});
    check_block_equals(rewritten, find(arrays2, "types"), std::vector<std::uint8_t>(5, 1));
    CHECK_FALSE(leftover_temporaries(dir.path));
  }
}

TEST_CASE("vtk: a snapshot without points or arrays is still a valid file") {
  TempDir dir;
  VtkSnapshot empty;
  const fs::path file = dir.path / "empty.vtu";
  write_vtu(file, empty);
  const std::string bytes = read_bytes(file);
  CHECK(bytes.find("<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\">") != std::string::npos);
  const auto arrays = check_structure(bytes);
  REQUIRE(arrays.size() == 5);
  for (std::size_t i = 1; i < arrays.size(); ++i) CHECK(arrays[i].bytes == 0);
}

TEST_CASE("vtk: an independent reader (VTK / meshio) sees exactly the values written") {
  const auto readers = available_readers();
  if (readers.empty()) {
    MESSAGE(
        "neither the Python 'vtk' (apt-get install python3-vtk9) nor 'meshio' module is importable "
        "by "
        "/usr/bin/python3: independent cross-check skipped, only the C++ structural checks ran");
    return;
  }
  TempDir dir;
  const SmallSnapshot s;
  const fs::path file = dir.path / "small.vtu";
  write_vtu(file, s.view());

  VtkSnapshot no_lines = s.view();
  no_lines.lines = {};
  no_lines.time = -1.5e-9;
  const fs::path file_no_lines = dir.path / "no_lines.vtu";
  write_vtu(file_no_lines, no_lines);
  nlohmann::json expected_no_lines = s.expected();
  expected_no_lines["lines"] = nlohmann::json::array();
  expected_no_lines["time"] = no_lines.time;

  for (const auto& reader : readers) {
    CAPTURE(reader);
    MESSAGE("cross-checking with Python " << reader);
    CHECK(run_reader(reader, file, s.expected()) == 0);
    CHECK(run_reader(reader, file_no_lines, expected_no_lines) == 0);
    // The checker must also notice a wrong expectation (guards against a checker that passes all).
    nlohmann::json wrong = s.expected();
    wrong["point_data"]["stress"]["values"][7] = s.stress[7] * (1 + 1e-9);
    CHECK(run_reader(reader, file, wrong, true) == 1);
  }
}

TEST_CASE("vtk: the .pvd series lists every snapshot and survives a restart") {
  TempDir dir;
  const SmallSnapshot s;
  fs::create_directories(dir.path / "vtk");
  const fs::path pvd = dir.path / "run.pvd";
  const std::vector<double> times = {0.0, 1e-4 / 3.0, 2.5e-4};

  VtkSeries series(pvd);
  CHECK(series.path() == pvd);
  CHECK_FALSE(fs::exists(pvd));  // nothing is written before the first snapshot
  for (std::size_t k = 0; k < times.size(); ++k) {
    VtkSnapshot snap = s.view();
    snap.time = times[k];
    const fs::path relative = fs::path("vtk") / ("step_" + std::to_string(k) + ".vtu");
    write_vtu(dir.path / relative, snap);
    series.add(times[k], relative);
  }
  REQUIRE(series.entries().size() == 3);
  CHECK(series.entries()[1].first == times[1]);
  CHECK(series.entries()[1].second == "vtk/step_1.vtu");
  CHECK_FALSE(leftover_temporaries(dir.path));

  const std::string text = read_bytes(pvd);
  CHECK(text.find("<VTKFile type=\"Collection\" version=\"1.0\"") != std::string::npos);
  CHECK(text.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"vtk/step_0.vtu\"/>") !=
        std::string::npos);
  CHECK(text.find("file=\"vtk/step_2.vtu\"") != std::string::npos);

  nlohmann::json expected;
  for (const auto& [time, file] : series.entries()) expected["entries"].push_back({time, file});

  // Restart from the second snapshot: a new series rebuilt from the kept entries, then one more.
  VtkSeries restarted(pvd);
  restarted.set_entries({series.entries()[0], series.entries()[1]});
  CHECK(read_bytes(pvd).find("step_2.vtu") == std::string::npos);
  VtkSnapshot snap = s.view();
  snap.time = 3e-4;
  write_vtu(dir.path / "vtk" / "step_2b.vtu", snap);
  restarted.add(3e-4, "vtk/step_2b.vtu");
  REQUIRE(restarted.entries().size() == 3);
  nlohmann::json expected_restart;
  for (const auto& [time, file] : restarted.entries())
    expected_restart["entries"].push_back({time, file});

  const auto readers = available_readers();
  if (readers.empty()) {
    MESSAGE("no Python VTK reader: .pvd checked in C++ only");
  }
  for (const auto& reader : readers) {
    CAPTURE(reader);
    CHECK(run_reader(reader, pvd, expected_restart) == 0);
    CHECK(run_reader(reader, pvd, expected, true) == 1);  // the pre-restart list is no longer there
  }
}

TEST_CASE("vtk: inconsistent snapshots are input errors, unwritable targets run errors") {
  TempDir dir;
  const SmallSnapshot s;
  const fs::path file = dir.path / "bad.vtu";

  VtkSnapshot snap = s.view();
  snap.point_data[0].components = 4;
  CHECK_THROWS_AS(write_vtu(file, snap), lpm::InputError);

  snap = s.view();
  snap.point_data[1].name = "displacement";
  CHECK_THROWS_AS(write_vtu(file, snap), lpm::InputError);

  snap = s.view();
  snap.point_data[1].name = "";
  CHECK_THROWS_AS(write_vtu(file, snap), lpm::InputError);

  snap = s.view();
  snap.point_data[2].data = nullptr;
  CHECK_THROWS_AS(write_vtu(file, snap), lpm::InputError);

  snap = s.view();
  snap.points = std::span<const double>(s.points.data(), 4);
  CHECK_THROWS_AS(write_vtu(file, snap), lpm::InputError);

  const std::vector<std::int32_t> out_of_range = {0, 5};
  snap = s.view();
  snap.lines = out_of_range;
  CHECK_THROWS_AS(write_vtu(file, snap), lpm::InputError);
  const std::vector<std::int32_t> odd = {0, 1, 2};
  snap.lines = odd;
  CHECK_THROWS_AS(write_vtu(file, snap), lpm::InputError);
  CHECK_FALSE(fs::exists(file));

  CHECK_THROWS_AS(write_vtu(dir.path / "missing" / "x.vtu", s.view()), lpm::RunError);
  CHECK_FALSE(fs::exists(dir.path / "missing"));

  VtkSeries series(dir.path / "run.pvd");
  CHECK_THROWS_AS(series.add(std::numeric_limits<double>::quiet_NaN(), "a.vtu"), lpm::InputError);
  CHECK(series.entries().empty());
  VtkSeries unwritable(dir.path / "missing" / "run.pvd");
  CHECK_THROWS_AS(unwritable.add(0.0, "a.vtu"), lpm::RunError);
  CHECK(unwritable.entries().empty());  // a failed add leaves the list as it was
}

TEST_CASE("vtk: write time for 1e6 points with 5 arrays (printed, not asserted)") {
  TempDir dir;
  constexpr std::size_t n = 1'000'000;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<double> points(3 * n), displacement(3 * n), velocity(3 * n), stress(6 * n);
  std::vector<float> damage(n);
  std::vector<std::int32_t> broken(n);
  for (auto& v : points) v = uniform(rng);
  for (auto& v : displacement) v = 1e-3 * uniform(rng);
  for (auto& v : velocity) v = uniform(rng);
  for (auto& v : stress) v = 1e8 * uniform(rng);
  for (std::size_t i = 0; i < n; ++i) {
    damage[i] = static_cast<float>(0.5 + 0.5 * uniform(rng));
    broken[i] = static_cast<std::int32_t>(i % 13);
  }
  std::vector<std::int32_t> lines;  // 1e5 broken bonds drawn as lines
  for (std::int32_t k = 0; k < 100'000; ++k) lines.insert(lines.end(), {10 * k, 10 * k + 1});

  VtkSnapshot snap;
  snap.points = points;
  snap.point_data = {
      {"displacement", 3, VtkPointArray::Type::Float64, displacement.data()},
      {"velocity", 3, VtkPointArray::Type::Float64, velocity.data()},
      {"stress", 6, VtkPointArray::Type::Float64, stress.data()},
      {"damage", 1, VtkPointArray::Type::Float32, damage.data()},
      {"broken_bonds", 1, VtkPointArray::Type::Int32, broken.data()},
  };
  snap.lines = lines;
  snap.time = 1.0;

  const fs::path file = dir.path / "big.vtu";
  double best = std::numeric_limits<double>::infinity();
  for (int repeat = 0; repeat < 3; ++repeat) {
    const auto start = std::chrono::steady_clock::now();
    write_vtu(file, snap);
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    best = std::min(best, elapsed.count());
  }
  const auto size = fs::file_size(file);
  std::ostringstream report;
  report.setf(std::ios::fixed);
  report.precision(1);
  report << "write_vtu: 1e6 points, 5 point arrays, 1e5 lines: " << static_cast<double>(size) / 1e6
         << " MB in " << best * 1e3
         << " ms (best of 3, incl. fsync) = " << static_cast<double>(size) / 1e6 / best << " MB/s";
  MESSAGE(report.str());

  // Structure only (cheap): header offsets chain to the file size, points land where expected.
  const std::string bytes = read_bytes(file);
  const auto arrays = check_structure(bytes);
  REQUIRE(arrays.size() == 10);
  CHECK(find(arrays, "Points").bytes == 3 * n * sizeof(double));
  CHECK(find(arrays, "stress").bytes == 6 * n * sizeof(double));
  CHECK(find(arrays, "connectivity").bytes == (n + 200'000) * sizeof(std::int64_t));
  CHECK(find(arrays, "types").bytes == n + 100'000);
}
