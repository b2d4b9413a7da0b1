#include "lpm/io/history.hpp"

#include <cstdio>

namespace lpm::io {

std::string history_header(const std::vector<std::string>& group_names) {
  std::string h = "increment,load_factor";
  for (const auto& g : group_names)
    for (const char* q : {"_ux", "_uy", "_uz", "_fx", "_fy", "_fz"}) h += "," + g + q;
  h += ",strain_energy,broken_bonds,bonds_broken_in_row,iterations,residual,external_work,released_"
       "energy,"
       "relaxation_loss,broken_fibre,broken_matrix,broken_shear,broken_interface,wall_seconds\n";
  return h;
}

std::string history_line(const HistoryRow& row) {
  char buf[64];
  std::string line = std::to_string(row.increment);
  auto add = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    line += buf;
  };
  add(row.load_factor);
  for (double v : row.group_values) add(v);
  add(row.strain_energy);
  line += "," + std::to_string(row.broken_bonds) + "," + std::to_string(row.bonds_broken_in_row) +
          "," + std::to_string(row.iterations);
  std::snprintf(buf, sizeof buf, ",%.6e", row.residual);
  line += buf;
  add(row.external_work);
  add(row.released_energy);
  add(row.relaxation_loss);
  for (auto count : row.broken_by_group) line += "," + std::to_string(count);
  std::snprintf(buf, sizeof buf, ",%.3f\n", row.wall_seconds);
  line += buf;
  return line;
}

}  // namespace lpm::io
