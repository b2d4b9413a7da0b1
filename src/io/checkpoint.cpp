#include "lpm/io/checkpoint.hpp"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "lpm/core/error.hpp"
#include "lpm/io/h5_archive.hpp"

namespace lpm::io {

namespace {

constexpr const char* kKind = "lpm-dr run checkpoint";

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

std::string join(const std::vector<std::string>& parts) {
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? "\n" : "") + parts[i];
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> parts;
  if (s.empty()) return parts;
  std::size_t begin = 0;
  for (;;) {
    const auto end = s.find('\n', begin);
    parts.push_back(s.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return parts;
}

/// Incremental XXH64 over several arrays: hash each array, then hash the list of hashes.
class Fingerprint {
 public:
  template <class T>
  void add(const std::vector<T>& v) {
    hashes_.push_back(v.size());
    hashes_.push_back(xxh64(v.data(), v.size() * sizeof(T)));
  }
  void add_bytes(const void* data, std::size_t size) {
    hashes_.push_back(size);
    hashes_.push_back(xxh64(data, size));
  }
  std::uint64_t value() const {
    return xxh64(hashes_.data(), hashes_.size() * sizeof(std::uint64_t));
  }

 private:
  std::vector<std::uint64_t> hashes_;
};

std::uint64_t get_u64_scalar(const H5Reader& in, const std::string& name) {
  return in.get_u64(name, 1)[0];
}

}  // namespace

std::string model_defining_json(const std::string& config_text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(config_text, nullptr, /*allow_exceptions=*/true,
                              /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file + ": malformed JSON: " + e.what());
  }
  if (j.is_object()) {
    j.erase("title");
    j.erase("output");
    if (auto s = j.find("solver"); s != j.end() && s->is_object()) {
      s->erase("max_iterations");
      if (s->empty()) j.erase(s);
    }
  }
  return j.dump();  // nlohmann::json keeps object keys sorted; numbers round-trip
}

std::uint64_t model_fingerprint(const app::Model& m) {
  Fingerprint f;
  const int grid[3] = {m.grid.nx, m.grid.ny, m.grid.nz};
  f.add_bytes(grid, sizeof grid);
  f.add_bytes(&m.grid.radius, sizeof m.grid.radius);
  f.add(m.particles.site);
  f.add(m.particles.position);
  f.add(m.particles.ply);
  f.add(m.bonds.row_begin);
  f.add(m.bonds.neighbour);
  f.add(m.bonds.direction);
  if (!m.bonds.weight.empty()) f.add(m.bonds.weight);  // surface correction (absent = none)
  f.add(m.constants.k);
  f.add(m.constants.T);
  f.add_bytes(m.constants.rest_length, sizeof m.constants.rest_length);
  f.add(m.boundary.dof_kind);
  f.add(m.boundary.prescribed_displacement);
  f.add(m.boundary.applied_force);
  for (const auto& g : m.boundary.groups) {
    f.add_bytes(g.name.data(), g.name.size());
    f.add(g.members);
    f.add_bytes(g.prescription.data(), sizeof g.prescription);
    f.add_bytes(g.value.data(), sizeof g.value);
  }
  return f.value();
}

std::uint64_t critical_hash(const std::vector<double>& critical) {
  if (critical.empty()) return 0;
  return xxh64(critical.data(), critical.size() * sizeof(double));
}

ModelIdentity identify(const app::Model& model, const std::string& config_text,
                       const std::vector<double>& critical) {
  ModelIdentity id;
  id.version = LPM_VERSION;
  id.title = model.scene.title;
  id.config = model.scene.source.string();
  id.scene_json = model_defining_json(config_text, id.config);
  id.scene_hash = xxh64(id.scene_json.data(), id.scene_json.size());
  id.model_fingerprint = model_fingerprint(model);
  id.critical_hash = critical_hash(critical);
  id.particles = static_cast<std::int64_t>(model.particles.size());
  id.bond_ends = static_cast<std::int64_t>(model.bonds.num_bond_ends());
  id.increments = model.scene.increments;
  for (const auto& g : model.boundary.groups) id.groups.push_back(g.name);
  return id;
}

CheckpointStats write_checkpoint(const std::filesystem::path& path, const ModelIdentity& id,
                                 const app::RunState& s, double wall_seconds,
                                 std::span<const std::uint8_t> bond_state,
                                 const std::vector<VtkSeries::Entry>& vtk_entries) {
  const auto start = std::chrono::steady_clock::now();
  H5Writer out(path);
  out.put_string("kind", kKind);
  out.put_scalar("layout_version", kCheckpointLayoutVersion);

  out.put_string("identity/version", id.version);
  out.put_string("identity/title", id.title);
  out.put_string("identity/config", id.config);
  out.put_string("identity/scene_json", id.scene_json);
  const std::uint64_t hashes[3] = {id.scene_hash, id.model_fingerprint, id.critical_hash};
  out.put("identity/scene_hash", std::span<const std::uint64_t>(hashes, 1));
  out.put("identity/model_fingerprint", std::span<const std::uint64_t>(hashes + 1, 1));
  out.put("identity/critical_hash", std::span<const std::uint64_t>(hashes + 2, 1));
  out.put_scalar("identity/particles", id.particles);
  out.put_scalar("identity/bond_ends", id.bond_ends);
  out.put_scalar("identity/increments", id.increments);
  out.put_string("identity/groups", join(id.groups));

  out.put_scalar("state/increment", std::int64_t{s.increment});
  out.put_scalar("state/lambda", s.lambda);
  out.put_scalar("state/lambda_before", s.lambda_before);
  out.put_scalar("state/cut_level", std::int64_t{s.cut_level});
  out.put_scalar("state/external_work", s.external_work);
  out.put_scalar("state/released_energy", s.released_energy);
  out.put_scalar("state/total_iterations", s.total_iterations);
  out.put_scalar("state/wall_seconds", wall_seconds);
  out.put_scalar("state/finished", std::int64_t{s.finished ? 1 : 0});
  out.put("state/displacement", std::span<const double>(s.displacement));
  out.put("state/displacement_before", std::span<const double>(s.displacement_before));
  out.put("bonds/state", bond_state);

  const std::size_t rows = s.history.size();
  std::vector<std::int64_t> increment(rows), broken(rows), broken_now(rows), iterations(rows),
      by_group(4 * rows);
  std::vector<double> load(rows), energy(rows), residual(rows), work(rows), released(rows),
      loss(rows), wall(rows), groups;
  for (std::size_t r = 0; r < rows; ++r) {
    const auto& h = s.history[r];
    increment[r] = h.increment;
    load[r] = h.load_factor;
    groups.insert(groups.end(), h.group_values.begin(), h.group_values.end());
    energy[r] = h.strain_energy;
    broken[r] = h.broken_bonds;
    broken_now[r] = h.bonds_broken_in_row;
    iterations[r] = h.iterations;
    residual[r] = h.residual;
    work[r] = h.external_work;
    released[r] = h.released_energy;
    loss[r] = h.relaxation_loss;
    for (int g = 0; g < 4; ++g) by_group[4 * r + g] = h.broken_by_group[g];
    wall[r] = h.wall_seconds;
  }
  out.put_scalar("history/rows", static_cast<std::int64_t>(rows));
  out.put("history/increment", std::span<const std::int64_t>(increment));
  out.put("history/load_factor", std::span<const double>(load));
  out.put("history/group_values", std::span<const double>(groups));
  out.put("history/strain_energy", std::span<const double>(energy));
  out.put("history/broken_bonds", std::span<const std::int64_t>(broken));
  out.put("history/bonds_broken_in_row", std::span<const std::int64_t>(broken_now));
  out.put("history/iterations", std::span<const std::int64_t>(iterations));
  out.put("history/residual", std::span<const double>(residual));
  out.put("history/external_work", std::span<const double>(work));
  out.put("history/released_energy", std::span<const double>(released));
  out.put("history/relaxation_loss", std::span<const double>(loss));
  out.put("history/broken_by_group", std::span<const std::int64_t>(by_group));
  out.put("history/wall_seconds", std::span<const double>(wall));

  std::vector<double> times;
  std::vector<std::string> files;
  for (const auto& [t, f] : vtk_entries) {
    times.push_back(t);
    files.push_back(f);
  }
  out.put("vtk/times", std::span<const double>(times));
  out.put_string("vtk/files", join(files));
  out.commit();

  CheckpointStats stats;
  std::error_code ec;
  stats.bytes = std::filesystem::file_size(path, ec);
  if (ec) stats.bytes = 0;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  const H5Reader in(path);  // InputError: missing, not HDF5, truncated, damaged, no marker
  const std::string where = "checkpoint " + quoted(path);
  auto bad = [&](const std::string& what) { return InputError(where + ": " + what); };
  if (!in.has("kind") || in.get_string("kind") != kKind)
    throw bad("not an lpm-dr run checkpoint (an lpm-dr archive of another kind)");
  const auto layout = in.scalar_i64("layout_version");
  if (layout < 1 || layout > kCheckpointLayoutVersion)
    throw bad("checkpoint layout version " + std::to_string(layout) +
              " is not supported (this lpm-dr reads 1.." +
              std::to_string(kCheckpointLayoutVersion) + ")");

  Checkpoint c;
  auto& id = c.identity;
  id.version = in.get_string("identity/version");
  id.title = in.get_string("identity/title");
  id.config = in.get_string("identity/config");
  id.scene_json = in.get_string("identity/scene_json");
  id.scene_hash = get_u64_scalar(in, "identity/scene_hash");
  id.model_fingerprint = get_u64_scalar(in, "identity/model_fingerprint");
  id.critical_hash = get_u64_scalar(in, "identity/critical_hash");
  id.particles = in.scalar_i64("identity/particles");
  id.bond_ends = in.scalar_i64("identity/bond_ends");
  id.increments = in.scalar_i64("identity/increments");
  id.groups = split(in.get_string("identity/groups"));
  if (xxh64(id.scene_json.data(), id.scene_json.size()) != id.scene_hash)
    throw bad("the stored scene does not match its hash (damaged or forged)");
  if (id.particles < 1 || id.bond_ends < 0 || id.increments < 1)
    throw bad("implausible particle/bond/increment counts");

  auto& s = c.state;
  const auto increment = in.scalar_i64("state/increment");
  const auto cut_level = in.scalar_i64("state/cut_level");
  if (increment < 1 || increment > id.increments + 1)
    throw bad("state/increment " + std::to_string(increment) + " is outside 1.." +
              std::to_string(id.increments + 1));
  if (cut_level < 0 || cut_level > 62)
    throw bad("state/cut_level " + std::to_string(cut_level) + " is out of range");
  s.increment = static_cast<int>(increment);
  s.cut_level = static_cast<int>(cut_level);
  s.lambda = in.scalar_f64("state/lambda");
  s.lambda_before = in.scalar_f64("state/lambda_before");
  if (!(s.lambda >= 0 && s.lambda <= 1 && s.lambda_before >= 0 && s.lambda_before <= s.lambda))
    throw bad("the stored load factors are out of range");
  s.external_work = in.scalar_f64("state/external_work");
  s.released_energy = in.scalar_f64("state/released_energy");
  s.total_iterations = in.scalar_i64("state/total_iterations");
  s.wall_offset = in.scalar_f64("state/wall_seconds");
  s.finished = in.scalar_i64("state/finished") != 0;
  const auto dofs = 3 * static_cast<std::size_t>(id.particles);
  s.displacement = in.get_f64("state/displacement", dofs);
  s.displacement_before = in.get_f64("state/displacement_before", dofs);
  c.bond_state = in.get_u8("bonds/state", static_cast<std::size_t>(id.bond_ends));

  const auto rows_i = in.scalar_i64("history/rows");
  if (rows_i < 0) throw bad("negative history row count");
  const auto rows = static_cast<std::size_t>(rows_i);
  const std::size_t per_row = 6 * id.groups.size();
  const auto increment_col = in.get_i64("history/increment", rows);
  const auto load = in.get_f64("history/load_factor", rows);
  const auto groups = in.get_f64("history/group_values", rows * per_row);
  const auto energy = in.get_f64("history/strain_energy", rows);
  const auto broken = in.get_i64("history/broken_bonds", rows);
  const auto broken_now = in.get_i64("history/bonds_broken_in_row", rows);
  const auto iterations = in.get_i64("history/iterations", rows);
  const auto residual = in.get_f64("history/residual", rows);
  const auto work = in.get_f64("history/external_work", rows);
  const auto released = in.get_f64("history/released_energy", rows);
  const auto loss = in.get_f64("history/relaxation_loss", rows);
  const auto by_group = in.get_i64("history/broken_by_group", 4 * rows);
  const auto wall = in.get_f64("history/wall_seconds", rows);
  s.history.resize(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    auto& h = s.history[r];
    if (increment_col[r] < 1 || increment_col[r] > id.increments)
      throw bad("history row " + std::to_string(r + 1) + " has increment " +
                std::to_string(increment_col[r]));
    h.increment = static_cast<int>(increment_col[r]);
    h.load_factor = load[r];
    h.group_values.assign(groups.begin() + static_cast<std::ptrdiff_t>(r * per_row),
                          groups.begin() + static_cast<std::ptrdiff_t>((r + 1) * per_row));
    h.strain_energy = energy[r];
    h.broken_bonds = broken[r];
    h.bonds_broken_in_row = broken_now[r];
    h.iterations = iterations[r];
    h.residual = residual[r];
    h.external_work = work[r];
    h.released_energy = released[r];
    h.relaxation_loss = loss[r];
    for (int g = 0; g < 4; ++g) h.broken_by_group[g] = by_group[4 * r + g];
    h.wall_seconds = wall[r];
  }

  const auto times = in.get_f64("vtk/times");
  const auto files = split(in.get_string("vtk/files"));
  if (files.size() != times.size()) throw bad("vtk/times and vtk/files differ in length");
  for (std::size_t k = 0; k < times.size(); ++k) c.vtk_entries.emplace_back(times[k], files[k]);
  return c;
}

namespace {
std::string describe_value(const nlohmann::json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

/// Human-readable list of what differs between two model-defining configs.
std::string scene_differences(const std::string& before_text, const std::string& after_text) {
  const auto before = nlohmann::json::parse(before_text, nullptr, false);
  const auto after = nlohmann::json::parse(after_text, nullptr, false);
  if (before.is_discarded() || after.is_discarded()) return "the model-defining config differs";
  const auto patch = nlohmann::json::diff(before, after);
  std::ostringstream out;
  std::size_t shown = 0;
  for (const auto& op : patch) {
    if (shown == 4) {
      out << "; and " << patch.size() - shown << " more";
      break;
    }
    const std::string pointer = op.value("path", "");
    std::string key = pointer.empty() ? "(root)" : pointer.substr(1);
    for (auto& ch : key)
      if (ch == '/') ch = '.';
    if (shown++) out << "; ";
    const std::string o = op.value("op", "");
    auto before_value = [&]() -> std::string {
      try {
        return describe_value(before.at(nlohmann::json::json_pointer(pointer)));
      } catch (const nlohmann::json::exception&) {
        return "?";
      }
    };
    const std::string after_value = op.contains("value") ? describe_value(op["value"]) : "?";
    const bool appended = key.size() >= 2 && key.compare(key.size() - 2, 2, ".-") == 0;
    if (appended) key.resize(key.size() - 2);
    if (appended && o == "add") {
      out << "an entry was added to " << key << " (" << after_value << ")";
    } else if (o == "replace") {
      out << key << " changed from " << before_value() << " to " << after_value;
    } else if (o == "add") {
      out << key << " was added (" << after_value << ")";
    } else if (o == "remove") {
      out << key << " was removed (was " << before_value() << ")";
    } else {
      out << key << " differs";
    }
  }
  return out.str();
}
}  // namespace

void check_compatible(const Checkpoint& c, const ModelIdentity& now,
                      const std::filesystem::path& path) {
  const auto& was = c.identity;
  const std::string where = "checkpoint " + quoted(path);
  if (was.version != now.version)
    throw InputError(where + " was written by lpm-dr " + was.version + "; this is lpm-dr " +
                     now.version +
                     ": a resumed run is only bitwise identical with the same program version");
  if (was.scene_hash != now.scene_hash) {
    const auto stem = [](const std::string& p) {
      return std::filesystem::path(p).filename().string();
    };
    const std::string differences = scene_differences(was.scene_json, now.scene_json);
    if (was.title != now.title || stem(was.config) != stem(now.config)) {
      throw InputError(where + " belongs to a different scene: it was written for '" + was.title +
                       "' (" + was.config + ", " + std::to_string(was.particles) + " particles, " +
                       std::to_string(was.bond_ends / 2) + " bonds), not for '" + now.title +
                       "' (" + now.config + ", " + std::to_string(now.particles) + " particles, " +
                       std::to_string(now.bond_ends / 2) + " bonds); differences: " + differences);
    }
    throw InputError(
        where +
        " does not match the config: the model was edited since the checkpoint was written (" +
        differences + "); only title, output.* and solver.max_iterations may change on a restart");
  }
  if (was.particles != now.particles || was.bond_ends != now.bond_ends ||
      was.groups != now.groups || was.increments != now.increments)
    throw InputError(where + ": the model built from the config has " +
                     std::to_string(now.particles) + " particles and " +
                     std::to_string(now.bond_ends / 2) + " bonds, the checkpoint's had " +
                     std::to_string(was.particles) + " and " + std::to_string(was.bond_ends / 2) +
                     " (same config, but this program builds the model differently)");
  if (was.model_fingerprint != now.model_fingerprint)
    throw InputError(
        where +
        ": the model built from the same config differs from the checkpoint's (lattice, bonds, "
        "constants or boundary; this program builds the model differently)");
  if (was.critical_hash != now.critical_hash)
    throw InputError(where +
                     ": the critical bond stretches computed from the same config differ from the "
                     "checkpoint's (this program derives them differently)");
}

void check_bond_states(const app::Model& model, std::span<const std::uint8_t> state,
                       const std::filesystem::path& path) {
  const auto& bonds = model.bonds;
  if (state.size() != bonds.num_bond_ends())
    throw InputError("checkpoint " + quoted(path) + ": " + std::to_string(state.size()) +
                     " bond states, the model has " + std::to_string(bonds.num_bond_ends()) +
                     " bond ends");
  for (std::size_t b = 0; b < state.size(); ++b) {
    if (state[b] != bonds::kIntact && state[b] != bonds::kBroken)
      throw InputError("checkpoint " + quoted(path) + ": bond end " + std::to_string(b) +
                       " has the invalid state " + std::to_string(state[b]));
  }
  for (std::size_t i = 0; i < model.particles.size(); ++i)
    for (std::uint32_t b = bonds.row_begin[i]; b < bonds.row_begin[i + 1]; ++b)
      if (static_cast<std::size_t>(bonds.neighbour[b]) > i && state[b] != state[bonds.mate(b)])
        throw InputError("checkpoint " + quoted(path) + ": the two ends of a bond of particle " +
                         std::to_string(i) + " disagree on whether it is broken");
}

}  // namespace lpm::io
