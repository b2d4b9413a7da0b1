#pragma once
// history.csv (docs/cli.md "Output directory"): one row per converged state.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lpm/output/record.hpp"

namespace lpm::output {

/// history.csv columns of output::HistoryRow::group_values, per boundary group (after its name).
inline constexpr std::string_view kGroupValueColumns[] = {"_ux", "_uy", "_uz", "_fx", "_fy", "_fz"};
/// history.csv columns of output::HistoryRow::broken_by_group (failure::DamageGroup order).
inline constexpr std::string_view kBrokenByGroupColumns[] = {"broken_fibre", "broken_matrix",
                                                             "broken_shear", "broken_interface"};

struct HistoryRow {
  int increment = 0;
  double load_factor = 0;
  std::vector<double> group_values;  // per group: ux, uy, uz, fx, fy, fz (use the accessors)
  double strain_energy = 0;
  std::int64_t broken_bonds = 0;  // total so far
  std::int64_t bonds_broken_in_row = 0;
  std::int64_t iterations = 0;
  double residual = 0;         // relative: ‖r‖ / reference
  double external_work = 0;    // Σ ∫ F·du over the loaded components (trapezoidal)
  double released_energy = 0;  // energy removed with broken bonds (at fixed displacement)
  double relaxation_loss = 0;  // external_work − strain_energy − released_energy
  std::array<std::int64_t, 4> broken_by_group{};  // fibre, matrix, shear, interface
  double wall_seconds = 0;

  /// Values per boundary group in group_values.
  static constexpr std::size_t kValuesPerGroup = std::size(kGroupValueColumns);
  /// Mean displacement of boundary group `group` along `axis` (0..2).
  double displacement(std::size_t group, int axis) const {
    return group_values[kValuesPerGroup * group + static_cast<std::size_t>(axis)];
  }
  /// Total force on boundary group `group` along `axis` (reaction, applied total or the force the
  /// rest of the body exerts on it, by the group's prescription).
  double force(std::size_t group, int axis) const {
    return group_values[kValuesPerGroup * group + 3 + static_cast<std::size_t>(axis)];
  }
  /// Append the next boundary group's values.
  void add_group(const std::array<double, 3>& mean_displacement,
                 const std::array<double, 3>& total_force) {
    for (const double u : mean_displacement) group_values.push_back(u);
    for (const double f : total_force) group_values.push_back(f);
  }

  /// The one list of the fields (output/record.hpp): history.csv columns in this order, checkpoint
  /// datasets history/<name> (docs/cli.md, output/checkpoint.hpp).
  template <class F>
  static constexpr void for_each_field(F&& f) {
    using R = HistoryRow;
    f(Field<R, int>{"increment", &R::increment});
    f(Field<R, double>{"load_factor", &R::load_factor});
    f(Field<R, std::vector<double>>{"group_values", &R::group_values, CsvFormat::exact,
                                    kGroupValueColumns});
    f(Field<R, double>{"strain_energy", &R::strain_energy});
    f(Field<R, std::int64_t>{"broken_bonds", &R::broken_bonds});
    f(Field<R, std::int64_t>{"bonds_broken_in_row", &R::bonds_broken_in_row});
    f(Field<R, std::int64_t>{"iterations", &R::iterations});
    f(Field<R, double>{"residual", &R::residual, CsvFormat::scientific});
    f(Field<R, double>{"external_work", &R::external_work});
    f(Field<R, double>{"released_energy", &R::released_energy});
    f(Field<R, double>{"relaxation_loss", &R::relaxation_loss});
    f(Field<R, std::array<std::int64_t, 4>>{"broken_by_group", &R::broken_by_group,
                                            CsvFormat::exact, kBrokenByGroupColumns});
    f(Field<R, double>{"wall_seconds", &R::wall_seconds, CsvFormat::fixed3});
  }
};
static_assert(field_count<HistoryRow>() == aggregate_arity<HistoryRow>(),
              "every HistoryRow member must be listed in HistoryRow::for_each_field");
static_assert(std::size(kBrokenByGroupColumns) ==
              std::tuple_size_v<decltype(HistoryRow::broken_by_group)>);

std::string history_header(const std::vector<std::string>& group_names);
std::string history_line(const HistoryRow& row);

}  // namespace lpm::output
