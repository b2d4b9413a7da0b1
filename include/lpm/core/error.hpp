#pragma once
// Error kinds map onto the CLI's exit codes (docs/cli.md): bad input → 2, a run that failed → 1.
#include <stdexcept>
#include <string>

namespace lpm {

/// The user's input (config, CLI flag, file) is wrong. Exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The run could not finish (divergence, iteration limit). Exit code 1.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lpm
