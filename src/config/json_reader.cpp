#include "lpm/config/json_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "lpm/core/error.hpp"

namespace lpm::config {

using nlohmann::json;

std::string describe(const json& value) {
  // Containers are not dumped: dump() recurses, and only scalars are quoted in messages.
  if (value.is_object()) return value.empty() ? "an empty object" : "an object";
  if (value.is_array()) return value.empty() ? "an empty array" : "an array";
  if (value.is_null()) return "null";
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  if (value.is_boolean()) return "the boolean " + text;
  if (value.is_string()) return "the string " + text;
  return text;
}

JsonObject::JsonObject(const json& value, std::string path, std::string file)
    : value_(value), path_(std::move(path)), file_(std::move(file)) {
  if (!value_.is_object()) {
    throw InputError(file_prefix() + (path_.empty() ? std::string("top level") : path_) +
                     ": expected an object, got " + describe(value_));
  }
}

std::string JsonObject::child_path(const std::string& key) const {
  const bool plain = key.find_first_of(". []\"") == std::string::npos;
  const std::string part = plain ? key : "\"" + key + "\"";
  return path_.empty() ? part : path_ + "." + part;
}

namespace {

// Whether `candidate` looks like a misspelling of `key`: equal but for case, or one character
// inserted, dropped or swapped with its neighbour. (Not a substituted character: that would
// take "E2" for a misspelt "E1".)
bool looks_like_typo(std::string candidate, std::string key) {
  for (auto* s : {&candidate, &key})
    for (auto& ch : *s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (candidate == key) return true;
  if (candidate.size() < key.size()) std::swap(candidate, key);
  if (candidate.size() == key.size() + 1) {  // one insertion
    std::size_t i = 0;
    while (i < key.size() && candidate[i] == key[i]) ++i;
    return candidate.compare(i + 1, std::string::npos, key, i, std::string::npos) == 0;
  }
  if (candidate.size() == key.size() && key.size() >= 2) {  // one transposition
    std::size_t i = 0;
    while (i < key.size() && candidate[i] == key[i]) ++i;
    return i + 1 < key.size() && candidate[i] == key[i + 1] && candidate[i + 1] == key[i] &&
           candidate.compare(i + 2, std::string::npos, key, i + 2, std::string::npos) == 0;
  }
  return false;
}

}  // namespace

void JsonObject::fail(const std::string& key, const std::string& expected) const {
  std::string got = has(key) ? describe(value_.at(key)) : "nothing (the key is missing)";
  if (!has(key)) {
    // A present key that nothing has read and that looks like the missing one is most likely a
    // typo.
    for (auto it = value_.begin(); it != value_.end(); ++it) {
      if (used_.count(it.key()) || it.key().size() > 64) continue;
      if (looks_like_typo(it.key(), key)) {
        got = "nothing (the key is missing; is \"" + it.key() + "\" a misspelling of it?)";
        break;
      }
    }
  }
  throw InputError(file_prefix() + child_path(key) + ": expected " + expected + ", got " + got);
}

void JsonObject::fail_here(const std::string& message) const {
  throw InputError(file_prefix() + (path_.empty() ? std::string("top level") : path_) + ": " +
                   message);
}

bool JsonObject::has(const std::string& key) const {
  return value_.contains(key);
}

const json& JsonObject::raw(const std::string& key) {
  if (!has(key)) fail(key, "a value");
  used_.insert(key);
  return value_.at(key);
}

double JsonObject::number(const std::string& key) {
  if (!has(key)) fail(key, "a number");
  const json& v = raw(key);
  if (!v.is_number()) fail(key, "a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(key, "a finite number");
  return d;
}

double JsonObject::number(const std::string& key, double fallback) {
  return has(key) ? number(key) : fallback;
}

double JsonObject::positive(const std::string& key) {
  if (!has(key)) fail(key, "a positive number");
  const double d = number(key);
  if (!(d > 0)) fail(key, "a positive number");
  return d;
}

double JsonObject::positive(const std::string& key, double fallback) {
  return has(key) ? positive(key) : fallback;
}

double JsonObject::non_negative(const std::string& key, double fallback) {
  if (!has(key)) return fallback;
  const double d = number(key);
  if (d < 0) fail(key, "a number >= 0");
  return d;
}

std::int64_t JsonObject::integer(const std::string& key, std::int64_t fallback, std::int64_t min,
                                 std::int64_t max) {
  if (!has(key)) return fallback;
  const json& v = raw(key);
  const std::string range =
      "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!v.is_number_integer() &&
      !(v.is_number_float() && std::nearbyint(v.get<double>()) == v.get<double>()))
    fail(key, range);
  const double d = v.get<double>();
  if (d < static_cast<double>(min) || d > static_cast<double>(max)) fail(key, range);
  return static_cast<std::int64_t>(d);
}

bool JsonObject::boolean(const std::string& key, bool fallback) {
  if (!has(key)) return fallback;
  const json& v = raw(key);
  if (!v.is_boolean()) fail(key, "true or false");
  return v.get<bool>();
}

std::string JsonObject::string(const std::string& key) {
  if (!has(key)) fail(key, "a string");
  const json& v = raw(key);
  if (!v.is_string()) fail(key, "a string");
  return v.get<std::string>();
}

std::string JsonObject::string(const std::string& key, const std::string& fallback) {
  return has(key) ? string(key) : fallback;
}

std::string JsonObject::choice(const std::string& key, const std::vector<std::string>& options,
                               const std::string& fallback) {
  if (!has(key)) return fallback;
  const std::string value = string(key);
  for (const auto& o : options)
    if (o == value) return value;
  std::string list;
  for (std::size_t i = 0; i < options.size(); ++i) list += (i ? ", \"" : "\"") + options[i] + "\"";
  fail(key, "one of " + list);
}

JsonObject JsonObject::object(const std::string& key) {
  if (!has(key)) fail(key, "an object");
  const json& v = raw(key);
  if (!v.is_object()) fail(key, "an object");
  return JsonObject(v, child_path(key), file_);
}

std::vector<double> JsonObject::numbers(const std::string& key, std::size_t count) {
  const std::string expected = "an array of " + std::to_string(count) + " numbers";
  if (!has(key)) fail(key, expected);
  const json& v = raw(key);
  if (!v.is_array() || v.size() != count) fail(key, expected);
  std::vector<double> out;
  for (const auto& e : v) {
    if (!e.is_number() || !std::isfinite(e.get<double>())) fail(key, expected);
    out.push_back(e.get<double>());
  }
  return out;
}

void JsonObject::finish() const {
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (!used_.count(it.key())) {
      throw InputError(file_prefix() + child_path(it.key()) +
                       ": unknown key (check the spelling; see docs/config.md for the keys of " +
                       (path_.empty() ? std::string("the top level") : path_) + ")");
    }
  }
}

}  // namespace lpm::config
