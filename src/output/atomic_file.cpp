#include "lpm/output/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "lpm/core/error.hpp"

namespace lpm::output {

std::filesystem::path temporary_path_for(const std::filesystem::path& target) {
  auto tmp = target;
  tmp += ".tmp." + std::to_string(::getpid());
  return tmp;
}

void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& target) {
  const int fd = ::open(temporary.c_str(), O_RDONLY);
  if (fd < 0) {
    throw RunError("cannot reopen '" + temporary.string() +
                   "' to flush it: " + std::strerror(errno));
  }
  const int sync_status = ::fsync(fd);
  ::close(fd);
  if (sync_status != 0) {
    throw RunError("cannot flush '" + temporary.string() + "': " + std::strerror(errno));
  }
  if (std::rename(temporary.c_str(), target.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::filesystem::remove(temporary);
    throw RunError("cannot rename '" + temporary.string() + "' to '" + target.string() +
                   "': " + reason);
  }
}

void write_file_atomically(const std::filesystem::path& target, std::string_view contents) {
  const auto tmp = temporary_path_for(target);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RunError("cannot write '" + tmp.string() + "': " + std::strerror(errno));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) throw RunError("write to '" + tmp.string() + "' failed (disk full?)");
  }
  commit_file(tmp, target);
}

void ensure_writable_directory(const std::filesystem::path& directory, const std::string& what) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) {
    throw InputError(what + ": cannot create directory '" + directory.string() +
                     "': " + ec.message());
  }
  if (!std::filesystem::is_directory(directory)) {
    throw InputError(what + ": '" + directory.string() + "' exists and is not a directory");
  }
  if (::access(directory.c_str(), W_OK | X_OK) != 0) {
    throw InputError(what + ": directory '" + directory.string() + "' is not writable");
  }
}

}  // namespace lpm::output
