#pragma once
// ParaView output: particle snapshots as VTK XML UnstructuredGrid files (.vtu, format version 1.0,
// header_type UInt64, little-endian, binary data in one raw <AppendedData> section) and the
// ParaView collection file (.pvd) that lists the snapshots of a run with their times.
//
// Every particle is one VTK_VERTEX cell, so ParaView shows the points in any representation;
// optional VTK_LINE cells (e.g. broken bonds) follow the vertices. The snapshot time is stored as
// FieldData "TimeValue". Files are written atomically (temporary sibling + rename).
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace lpm::output {

/// One point-data array: `components * num_points` values of `type`, tightly packed, tuple-major.
/// Components: 1 (scalar), 3 (vector), 6 (symmetric tensor xx,yy,zz,xy,yz,xz, VTK's order) or
/// 9 (full tensor, row-major). The data is not copied; it must outlive the write_vtu call.
struct VtkPointArray {
  enum class Type { Float64, Float32, Int32, UInt8 };
  std::string name;
  int components = 1;
  Type type = Type::Float64;
  const void* data = nullptr;
};

/// Size in bytes of one value of `type`.
std::size_t value_size(VtkPointArray::Type type);
/// VTK XML name of `type` ("Float64", "Float32", "Int32", "UInt8").
const char* vtk_type_name(VtkPointArray::Type type);

struct VtkSnapshot {
  std::span<const double> points;         ///< 3*num_points, xyz interleaved (current positions)
  std::vector<VtkPointArray> point_data;  ///< written in this order
  std::span<const std::int32_t> lines;    ///< optional: 2*num_lines point indices (VTK_LINE cells)
  double time = 0;                        ///< stored as FieldData TimeValue
};

/// VTK cell type codes used by write_vtu.
inline constexpr std::uint8_t vtk_vertex = 1;
inline constexpr std::uint8_t vtk_line = 3;

/// Write `snapshot` to `path` atomically. The cells are num_points VTK_VERTEX cells (cell i is
/// point i) followed by one VTK_LINE per pair in `lines`; connectivity and offsets are Int64.
/// Throws InputError for an inconsistent snapshot (sizes, components, duplicate or empty names,
/// line indices out of range) and RunError if the file cannot be written.
void write_vtu(const std::filesystem::path& path, const VtkSnapshot& snapshot);

/// Write the parallel file (.pvtu, PUnstructuredGrid) of a snapshot written as pieces, atomically:
/// it declares `arrays` (name, type, components; the data is not read) and the Float64 points of
/// write_vtu, and lists `pieces` (paths relative to the .pvtu's directory) in order. RunError if
/// the file cannot be written, InputError for no pieces.
void write_pvtu(const std::filesystem::path& path, const std::vector<VtkPointArray>& arrays,
                const std::vector<std::string>& pieces);

/// The ParaView collection (.pvd) of a run's snapshots. Each change rewrites the file atomically,
/// so it always lists exactly entries().
class VtkSeries {
 public:
  /// (time, path of the .vtu relative to the .pvd's directory, in generic '/' form)
  using Entry = std::pair<double, std::string>;

  /// `writes`: false keeps the list without writing the file (the processes of a distributed
  /// run other than the one that writes the shared files).
  explicit VtkSeries(std::filesystem::path pvd_path, bool writes = true);

  /// Append a snapshot and rewrite the .pvd. Throws InputError for a non-finite time.
  void add(double time, const std::filesystem::path& vtu_relative_path);

  /// Replace all entries (e.g. with those up to the restart time after a restart) and rewrite
  /// the .pvd. Throws InputError for a non-finite time.
  void set_entries(std::vector<Entry> entries);

  const std::vector<Entry>& entries() const { return entries_; }
  const std::filesystem::path& path() const { return pvd_path_; }

 private:
  void write() const;

  std::filesystem::path pvd_path_;
  bool writes_ = true;
  std::vector<Entry> entries_;
};

}  // namespace lpm::output
