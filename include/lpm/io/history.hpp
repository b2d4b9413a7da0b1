#pragma once
// history.csv (docs/cli.md "Output directory"): one row per converged state.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lpm::io {

struct HistoryRow {
  int increment = 0;
  double load_factor = 0;
  std::vector<double> group_values;  // per group: ux, uy, uz, fx, fy, fz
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
};

std::string history_header(const std::vector<std::string>& group_names);
std::string history_line(const HistoryRow& row);

}  // namespace lpm::io
