#include "lpm/output/history.hpp"

#include <cstdio>
#include <type_traits>

namespace lpm::output {

namespace {

// One CSV cell: integers in decimal, floating-point values in the field's format.
template <class T>
std::string cell(T value, CsvFormat format) {
  if constexpr (std::is_integral_v<T>) {
    return std::to_string(value);
  } else {
    char buf[64];
    switch (format) {
      case CsvFormat::exact:
        std::snprintf(buf, sizeof buf, "%.17g", value);
        break;
      case CsvFormat::scientific:
        std::snprintf(buf, sizeof buf, "%.6e", value);
        break;
      case CsvFormat::fixed3:
        std::snprintf(buf, sizeof buf, "%.3f", value);
        break;
    }
    return buf;
  }
}

// Comma-separated cells.
class CsvLine {
 public:
  void add(const std::string& text) {
    if (!first_) text_ += ',';
    first_ = false;
    text_ += text;
  }
  std::string end() { return text_ + '\n'; }

 private:
  std::string text_;
  bool first_ = true;
};

}  // namespace

std::string history_header(const std::vector<std::string>& group_names) {
  CsvLine line;
  HistoryRow::for_each_field([&](const auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    if constexpr (std::is_arithmetic_v<T>) {
      line.add(std::string(field.name));
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {  // per boundary group
      for (const auto& g : group_names)
        for (const auto suffix : field.columns) line.add(g + std::string(suffix));
    } else if constexpr (kIsStdArray<T>) {
      for (const auto name : field.columns) line.add(std::string(name));
    } else {
      static_assert(kUnhandledFieldType<T>, "history.csv: no columns for this field type");
    }
  });
  return line.end();
}

std::string history_line(const HistoryRow& row) {
  CsvLine line;
  HistoryRow::for_each_field([&](const auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    const auto& value = row.*field.member;
    if constexpr (std::is_arithmetic_v<T>) {
      line.add(cell(value, field.csv));
    } else if constexpr (std::is_same_v<T, std::vector<double>> || kIsStdArray<T>) {
      for (const auto v : value) line.add(cell(v, field.csv));
    } else {
      static_assert(kUnhandledFieldType<T>, "history.csv: no cells for this field type");
    }
  });
  return line.end();
}

}  // namespace lpm::output
