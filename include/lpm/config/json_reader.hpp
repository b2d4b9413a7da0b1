#pragma once
// Strict JSON access: every read names its JSON path, every object is checked for unknown keys
// (a typo must never be silently ignored), every error says what was expected.
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace lpm::config {

class JsonObject {
 public:
  /// `file` starts every message; empty: they start with the JSON path (the caller names the file).
  JsonObject(const nlohmann::json& value, std::string path, std::string file);

  bool has(const std::string& key) const;
  const nlohmann::json& raw(const std::string& key);  // marks used; throws if missing
  std::string child_path(const std::string& key) const;

  double number(const std::string& key);
  double number(const std::string& key, double fallback);
  double positive(const std::string& key);
  double positive(const std::string& key, double fallback);
  double non_negative(const std::string& key, double fallback);
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t min,
                       std::int64_t max);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key);
  std::string string(const std::string& key, const std::string& fallback);
  std::string choice(const std::string& key, const std::vector<std::string>& options,
                     const std::string& fallback);
  JsonObject object(const std::string& key);
  std::vector<double> numbers(const std::string& key, std::size_t count);

  /// Throws if any key was never read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& expected) const;
  [[noreturn]] void fail_here(const std::string& message) const;
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  const nlohmann::json& value() const { return value_; }

 private:
  std::string file_prefix() const { return file_.empty() ? std::string() : file_ + ": "; }

  const nlohmann::json& value_;
  std::string path_;
  std::string file_;
  std::set<std::string> used_;
};

/// Short human description of a JSON value for error messages ("the string \"abc\"", "null").
std::string describe(const nlohmann::json& value);

}  // namespace lpm::config
