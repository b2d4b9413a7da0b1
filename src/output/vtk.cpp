#include "lpm/output/vtk.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <string_view>

#include "lpm/core/error.hpp"
#include "lpm/output/atomic_file.hpp"

namespace lpm::output {

static_assert(std::endian::native == std::endian::little,
              "write_vtu writes the machine's bytes and declares them LittleEndian");

namespace {

std::string xml_escaped(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// Shortest decimal text that reads back as the same double.
std::string shortest(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return {buffer.data(), result.ptr};
}

/// One block of the appended section: where its bytes come from and how many there are.
struct Block {
  std::uint64_t bytes = 0;
  const void* data = nullptr;  ///< nullptr: generated while writing (cell arrays)
};

class AppendedWriter {
 public:
  AppendedWriter(std::ofstream& out, const std::filesystem::path& path) : out_(out), path_(path) {}

  void raw(const void* data, std::uint64_t bytes) {
    out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
    if (!out_) throw RunError("write to '" + path_.string() + "' failed (disk full?)");
  }

  void count(std::uint64_t bytes) { raw(&bytes, sizeof bytes); }

  /// Write `n` values value(0..n-1) through a fixed-size buffer (no n-sized allocation).
  template <typename T, typename F>
  void generated(std::size_t n, F&& value) {
    constexpr std::size_t chunk = std::size_t{1} << 16;
    std::vector<T> buffer(std::min(n, chunk));
    for (std::size_t begin = 0; begin < n; begin += chunk) {
      const std::size_t end = std::min(n, begin + chunk);
      for (std::size_t i = begin; i < end; ++i) buffer[i - begin] = value(i);
      raw(buffer.data(), (end - begin) * sizeof(T));
    }
  }

 private:
  std::ofstream& out_;
  const std::filesystem::path& path_;
};

void check_snapshot(const VtkSnapshot& snapshot) {
  if (snapshot.points.size() % 3 != 0) {
    throw InputError("VTK snapshot: points has " + std::to_string(snapshot.points.size()) +
                     " values, not a multiple of 3");
  }
  const std::size_t num_points = snapshot.points.size() / 3;
  std::set<std::string_view> names;
  for (const auto& array : snapshot.point_data) {
    if (array.name.empty()) throw InputError("VTK snapshot: a point-data array has an empty name");
    if (!names.insert(array.name).second) {
      throw InputError("VTK snapshot: point-data array '" + array.name + "' appears twice");
    }
    if (array.components != 1 && array.components != 3 && array.components != 6 &&
        array.components != 9) {
      throw InputError("VTK snapshot: point-data array '" + array.name + "' has " +
                       std::to_string(array.components) + " components (expected 1, 3, 6 or 9)");
    }
    if (array.data == nullptr && num_points > 0) {
      throw InputError("VTK snapshot: point-data array '" + array.name + "' has no data");
    }
  }
  if (snapshot.lines.size() % 2 != 0) {
    throw InputError("VTK snapshot: lines has " + std::to_string(snapshot.lines.size()) +
                     " indices, not a multiple of 2");
  }
  for (const std::int32_t index : snapshot.lines) {
    if (index < 0 || static_cast<std::size_t>(index) >= num_points) {
      throw InputError("VTK snapshot: line point index " + std::to_string(index) +
                       " is outside [0, " + std::to_string(num_points) + ")");
    }
  }
}

}  // namespace

std::size_t value_size(VtkPointArray::Type type) {
  switch (type) {
    case VtkPointArray::Type::Float64:
      return 8;
    case VtkPointArray::Type::Float32:
      return 4;
    case VtkPointArray::Type::Int32:
      return 4;
    case VtkPointArray::Type::UInt8:
      return 1;
  }
  throw InputError("VTK: unknown array type");
}

const char* vtk_type_name(VtkPointArray::Type type) {
  switch (type) {
    case VtkPointArray::Type::Float64:
      return "Float64";
    case VtkPointArray::Type::Float32:
      return "Float32";
    case VtkPointArray::Type::Int32:
      return "Int32";
    case VtkPointArray::Type::UInt8:
      return "UInt8";
  }
  throw InputError("VTK: unknown array type");
}

void write_vtu(const std::filesystem::path& path, const VtkSnapshot& snapshot) {
  check_snapshot(snapshot);
  const std::size_t num_points = snapshot.points.size() / 3;
  const std::size_t num_lines = snapshot.lines.size() / 2;
  const std::size_t num_cells = num_points + num_lines;
  const std::size_t connectivity_size = num_points + 2 * num_lines;

  // The appended blocks in file order; each is preceded by its UInt64 byte count.
  std::vector<Block> blocks;
  blocks.push_back({sizeof(double), &snapshot.time});
  for (const auto& array : snapshot.point_data) {
    blocks.push_back({static_cast<std::uint64_t>(num_points) *
                          static_cast<std::uint64_t>(array.components) * value_size(array.type),
                      array.data});
  }
  blocks.push_back({num_points * 3 * sizeof(double), snapshot.points.data()});
  blocks.push_back({connectivity_size * sizeof(std::int64_t), nullptr});
  blocks.push_back({num_cells * sizeof(std::int64_t), nullptr});
  blocks.push_back({num_cells * sizeof(std::uint8_t), nullptr});

  std::vector<std::uint64_t> offsets;
  std::uint64_t offset = 0;
  for (const auto& block : blocks) {
    offsets.push_back(offset);
    offset += sizeof(std::uint64_t) + block.bytes;
  }
  std::size_t next = 0;
  const auto offset_attr = [&] {
    return " format=\"appended\" offset=\"" + std::to_string(offsets[next++]) + "\"/>\n";
  };

  std::string header;
  header.reserve(2048 + 128 * snapshot.point_data.size());
  header += "<?xml version=\"1.0\"?>\n";
  header +=
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n";
  header += "  <UnstructuredGrid>\n";
  header += "    <FieldData>\n";
  header +=
      "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\"" + offset_attr();
  header += "    </FieldData>\n";
  header += "    <Piece NumberOfPoints=\"" + std::to_string(num_points) + "\" NumberOfCells=\"" +
            std::to_string(num_cells) + "\">\n";
  header += "      <PointData>\n";
  for (const auto& array : snapshot.point_data) {
    header += "        <DataArray type=\"";
    header += vtk_type_name(array.type);
    header += "\" Name=\"" + xml_escaped(array.name) + "\" NumberOfComponents=\"" +
              std::to_string(array.components) + "\"" + offset_attr();
  }
  header += "      </PointData>\n";
  header += "      <Points>\n";
  header += "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"" +
            offset_attr();
  header += "      </Points>\n";
  header += "      <Cells>\n";
  header += "        <DataArray type=\"Int64\" Name=\"connectivity\"" + offset_attr();
  header += "        <DataArray type=\"Int64\" Name=\"offsets\"" + offset_attr();
  header += "        <DataArray type=\"UInt8\" Name=\"types\"" + offset_attr();
  header += "      </Cells>\n";
  header += "    </Piece>\n";
  header += "  </UnstructuredGrid>\n";
  header += "  <AppendedData encoding=\"raw\">\n   _";
  static constexpr std::string_view footer = "\n  </AppendedData>\n</VTKFile>\n";

  const auto tmp = temporary_path_for(path);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw RunError("cannot write '" + tmp.string() + "': " + std::strerror(errno));
      AppendedWriter writer(out, tmp);
      writer.raw(header.data(), header.size());
      for (std::size_t b = 0; b + 3 < blocks.size(); ++b) {
        writer.count(blocks[b].bytes);
        if (blocks[b].bytes > 0) writer.raw(blocks[b].data, blocks[b].bytes);
      }
      const auto line_point = [&](std::size_t k) {
        return static_cast<std::int64_t>(snapshot.lines[k]);
      };
      writer.count(blocks[blocks.size() - 3].bytes);
      writer.generated<std::int64_t>(connectivity_size, [&](std::size_t i) {
        return i < num_points ? static_cast<std::int64_t>(i) : line_point(i - num_points);
      });
      writer.count(blocks[blocks.size() - 2].bytes);
      writer.generated<std::int64_t>(num_cells, [&](std::size_t i) {
        return static_cast<std::int64_t>(i < num_points ? i + 1
                                                        : num_points + 2 * (i + 1 - num_points));
      });
      writer.count(blocks[blocks.size() - 1].bytes);
      writer.generated<std::uint8_t>(
          num_cells, [&](std::size_t i) { return i < num_points ? vtk_vertex : vtk_line; });
      writer.raw(footer.data(), footer.size());
      out.flush();
      if (!out) throw RunError("write to '" + tmp.string() + "' failed (disk full?)");
    }
    commit_file(tmp, path);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

void write_pvtu(const std::filesystem::path& path, const std::vector<VtkPointArray>& arrays,
                const std::vector<std::string>& pieces) {
  if (pieces.empty()) throw InputError("VTK: '" + path.string() + "' would list no pieces");
  std::string text;
  text += "<?xml version=\"1.0\"?>\n";
  text +=
      "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n";
  text += "  <PUnstructuredGrid GhostLevel=\"0\">\n";
  text += "    <PPointData>\n";
  for (const auto& array : arrays) {
    text += "      <PDataArray type=\"";
    text += vtk_type_name(array.type);
    text += "\" Name=\"" + xml_escaped(array.name) + "\" NumberOfComponents=\"" +
            std::to_string(array.components) + "\"/>\n";
  }
  text += "    </PPointData>\n";
  text += "    <PPoints>\n";
  text += "      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n";
  text += "    </PPoints>\n";
  text += "    <PCells>\n";
  text += "      <PDataArray type=\"Int64\" Name=\"connectivity\"/>\n";
  text += "      <PDataArray type=\"Int64\" Name=\"offsets\"/>\n";
  text += "      <PDataArray type=\"UInt8\" Name=\"types\"/>\n";
  text += "    </PCells>\n";
  for (const auto& piece : pieces) text += "    <Piece Source=\"" + xml_escaped(piece) + "\"/>\n";
  text += "  </PUnstructuredGrid>\n";
  text += "</VTKFile>\n";
  write_file_atomically(path, text);
}

VtkSeries::VtkSeries(std::filesystem::path pvd_path, bool writes)
    : pvd_path_(std::move(pvd_path)), writes_(writes) {}

void VtkSeries::add(double time, const std::filesystem::path& vtu_relative_path) {
  if (!std::isfinite(time)) throw InputError("VTK series: snapshot time must be finite");
  entries_.emplace_back(time, vtu_relative_path.generic_string());
  try {
    write();
  } catch (...) {
    entries_.pop_back();
    throw;
  }
}

void VtkSeries::set_entries(std::vector<Entry> entries) {
  for (const auto& entry : entries) {
    if (!std::isfinite(entry.first)) throw InputError("VTK series: snapshot time must be finite");
  }
  entries_.swap(entries);
  try {
    write();
  } catch (...) {
    entries_.swap(entries);
    throw;
  }
}

void VtkSeries::write() const {
  if (!writes_) return;
  std::string text;
  text += "<?xml version=\"1.0\"?>\n";
  text +=
      "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n";
  text += "  <Collection>\n";
  for (const auto& [time, file] : entries_) {
    text += "    <DataSet timestep=\"" + shortest(time) + "\" group=\"\" part=\"0\" file=\"" +
            xml_escaped(file) + "\"/>\n";
  }
  text += "  </Collection>\n";
  text += "</VTKFile>\n";
  write_file_atomically(pvd_path_, text);
}

}  // namespace lpm::output
