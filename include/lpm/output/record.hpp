#pragma once
// Records declared once: a record type (output::HistoryRow, output::RunState) lists its fields in
// one static member function template,
//
//   template <class F> static constexpr void for_each_field(F&& f);
//
// that calls `f(output::Field<Record, T>{...})` once per data member, in declaration order. That
// list drives every place that handles the fields one by one: the history.csv columns
// (output/history.cpp), the checkpoint's datasets on write and read (output/checkpoint.cpp) and the
// copies of a run state (app/simulation.cpp, the executable's last good state). Each of those
// visitors ends in a static_assert, so a field of a type it does not know is a compile error, never
// a silently skipped field.
//
// A data member that is not in the list is a compile error too: next to each record,
//   static_assert(output::field_count<Record>() == output::aggregate_arity<Record>());
// compares the list's length with the number of members the compiler counts in the aggregate.
#include <array>
#include <cstddef>
#include <span>
#include <string_view>
#include <utility>

namespace lpm::output {

/// How a floating-point field is printed in a CSV file (integers are always plain decimals).
enum class CsvFormat {
  exact,       // %.17g: round-trips every double
  scientific,  // %.6e
  fixed3,      // %.3f
};

/// One field of a record: its name (checkpoint dataset and CSV column), the member, and for
/// multi-valued members the names of their columns. A std::array member has one column per
/// element (`columns` are the full names); a std::vector<double> member of output::HistoryRow holds
/// `columns.size()` values per boundary group (`columns` are suffixes to each group's name).
template <class Record, class T>
struct Field {
  using record_type = Record;
  using value_type = T;
  std::string_view name;
  T Record::*member;
  CsvFormat csv = CsvFormat::exact;
  std::span<const std::string_view> columns = {};
};

/// Number of entries in Record::for_each_field.
template <class Record>
constexpr std::size_t field_count() {
  std::size_t n = 0;
  Record::for_each_field([&n](const auto&) { ++n; });
  return n;
}

namespace detail {
// Converts to anything; only used in unevaluated brace-initialisations.
struct AnyValue {
  template <class T>
  constexpr operator T() const;  // NOLINT(google-explicit-constructor): declared only
};

template <class T, std::size_t... I>
constexpr bool brace_initialisable(std::index_sequence<I...>) {
  return requires {
    T{(static_cast<void>(I), AnyValue{})...};
  };
}
}  // namespace detail

/// Number of data members of the aggregate T: the largest N for which T{x1, ..., xN} compiles
/// (each member takes one initialiser, std::array and std::vector members included).
template <class T, std::size_t N = 0>
constexpr std::size_t aggregate_arity() {
  if constexpr (detail::brace_initialisable<T>(std::make_index_sequence<N + 1>{}))
    return aggregate_arity<T, N + 1>();
  else
    return N;
}

/// std::array members (one column or dataset row entry per element).
template <class T>
inline constexpr bool kIsStdArray = false;
template <class E, std::size_t N>
inline constexpr bool kIsStdArray<std::array<E, N>> = true;

/// For the `static_assert(false)` of a visitor that meets a field type it does not handle.
template <class T>
inline constexpr bool kUnhandledFieldType = false;

}  // namespace lpm::output
