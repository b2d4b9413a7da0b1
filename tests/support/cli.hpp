#pragma once
// Running the lpm-dr binary (LPM_BINARY, set by tests/CMakeLists.txt) from tests, and reading the
// CSV files it writes.
#include <doctest/doctest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "files.hpp"

namespace lpm::test {

struct CliRun {
  int exit_code;
  std::string out, err;
};

inline std::string quote(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

/// `lpm-dr ARGS` with stdout and stderr captured in files under `dir`.
inline CliRun run_cli(const std::string& args, const std::filesystem::path& dir) {
  const auto out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd =
      std::string(LPM_BINARY) + " " + args + " > " + quote(out) + " 2> " + quote(err);
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

using Columns = std::map<std::string, std::vector<double>>;

/// A CSV file by column name. Every row must be complete and every value a finite number.
inline Columns read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream head(line);
  for (std::string n; std::getline(head, n, ',');) names.push_back(n);
  Columns cols;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::size_t c = 0;
    for (std::string v; std::getline(row, v, ','); ++c) {
      const double x = std::stod(v);  // also parses "nan"/"inf": checked next
      INFO(path.string() << ": column " << names.at(c) << " = " << v);
      REQUIRE(std::isfinite(x));
      cols[names.at(c)].push_back(x);
    }
    REQUIRE(c == names.size());
  }
  return cols;
}

}  // namespace lpm::test
