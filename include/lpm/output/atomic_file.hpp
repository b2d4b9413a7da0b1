#pragma once
// Output files are never left half-written: write to a temporary sibling, flush it to disk,
// then rename over the target (rename is atomic on POSIX file systems).
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace lpm::output {

/// Temporary sibling path used while writing `target` (same directory, so rename is atomic).
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

/// fsync the file and atomically rename it to `target`. Throws RunError on failure.
void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& target);

/// Write `contents` to `target` atomically.
void write_file_atomically(const std::filesystem::path& target, std::string_view contents);

/// Create `directory` (and parents) and check that it is writable; throws InputError naming
/// `what` (e.g. "output.directory") otherwise.
void ensure_writable_directory(const std::filesystem::path& directory, const std::string& what);

}  // namespace lpm::output
