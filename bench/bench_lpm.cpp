// bench_lpm — performance harness for the lpm-dr engine (issue "Performance", parts 1 and 5).
//
// Builds generated scenes through the public library API (lpm::config::parse_scene on a generated
// JSON string, then lpm::app::build_model) and measures, per scene:
//   * memory per particle (VmRSS and malloc in-use bytes before/after building the model and
//     allocating a solver; peak VmHWM during the build);
//   * force-evaluation time (lpm::forces::internal_forces, both passes, each pass timed on its
//     own) per bond end and per particle, median of N repetitions, for each thread count, and
//     the speed-up;
//   * the achieved bandwidth of the force pass under a stated minimum-traffic model, as a
//     fraction of a STREAM-like copy/triad bandwidth measured in the same run;
//   * iterations, force evaluations and wall time of DynamicRelaxation::relax to equilibrium
//     on a loaded block (x- face clamped, x+ face pulled along x, y/z of it held), cold start;
//   * optionally the equilibrium displacement field (site index + displacement, binary) of the
//     isotropic Cauchy block, for the particle-by-particle comparison with LAMMPS
//     (bench/lammps_peer.py).
// Output: a table on stdout and, with --json FILE, everything in machine-readable form.
// Timings on a shared machine are measurements, never pass/fail.
#include <malloc.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <cxxopts.hpp>
#include <nlohmann/json.hpp>

#include "lpm/app/model.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/core/error.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/solver/solver.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// CPU time of the calling thread: with one OpenMP thread, the time the kernel really ran,
/// unaffected by the process being descheduled on a busy machine (cache sharing still shows).
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double minimum(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
}

// ---------------------------------------------------------------------------------------------
// Memory probes.

/// A field of /proc/self/status in bytes (VmRSS, VmHWM), 0 if unavailable.
std::size_t proc_status_bytes(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t len = std::strlen(key);
  while (std::getline(in, line)) {
    if (line.compare(0, len, key) == 0 && line.size() > len && line[len] == ':') {
      std::istringstream rest(line.substr(len + 1));
      std::size_t kb = 0;
      rest >> kb;
      return kb * 1024;
    }
  }
  return 0;
}

/// Reset VmHWM to the current RSS (Linux: write "5" to /proc/self/clear_refs). False if refused.
bool reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out) return false;
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

struct MemoryProbe {
  std::size_t rss = 0;   // VmRSS
  std::size_t heap = 0;  // malloc in-use bytes: arena + mmapped chunks
};

MemoryProbe probe_memory() {
  malloc_trim(0);
  MemoryProbe p;
  p.rss = proc_status_bytes("VmRSS");
  const struct mallinfo2 mi = mallinfo2();
  p.heap = mi.uordblks + mi.hblkhd;
  return p;
}

double signed_diff(std::size_t after, std::size_t before) {
  return static_cast<double>(after) - static_cast<double>(before);
}

// ---------------------------------------------------------------------------------------------
// Background load: CPU time used by other processes during a measurement, in cores
// ((Δ busy jiffies of the machine − Δ jiffies of this process) / Δ wall). On a shared 2-core
// machine a value above ~0.3 means the 2-thread figures are contaminated.

struct CpuSnapshot {
  double busy = 0, self = 0;
  Clock::time_point when = Clock::now();
};

CpuSnapshot cpu_snapshot() {
  CpuSnapshot s;
  {
    std::ifstream in("/proc/stat");
    std::string cpu;
    double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
    in >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal;
    s.busy = user + nice + system + irq + softirq + steal;
  }
  {
    std::ifstream in("/proc/self/stat");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto close = text.rfind(')');  // the command name may contain spaces
    if (close != std::string::npos) {
      std::istringstream rest(text.substr(close + 2));
      std::string field;
      double utime = 0, stime = 0;
      for (int k = 3; k <= 15 && rest >> field; ++k) {
        if (k == 14) utime = std::stod(field);
        if (k == 15) stime = std::stod(field);
      }
      s.self = utime + stime;
    }
  }
  s.when = Clock::now();
  return s;
}

double foreign_load(const CpuSnapshot& a, const CpuSnapshot& b) {
  const double hz = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double wall = std::chrono::duration<double>(b.when - a.when).count();
  if (wall <= 0) return 0.0;
  return std::max(0.0, ((b.busy - a.busy) - (b.self - a.self)) / hz / wall);
}

/// Wait (up to max_seconds) until other processes use less than `threshold` cores, sampled over
/// 0.5 s windows. Returns the seconds waited; used before multi-threaded measurements.
double wait_until_quiet(double max_seconds, double threshold = 0.25) {
  const auto t0 = Clock::now();
  while (seconds_since(t0) < max_seconds) {
    const CpuSnapshot a = cpu_snapshot();
    usleep(500000);
    if (foreign_load(a, cpu_snapshot()) < threshold) break;
  }
  return seconds_since(t0);
}

// ---------------------------------------------------------------------------------------------
// Scenes.

struct SceneSpec {
  std::string
      material;       // "cauchy" (isotropic, nu = 0.25: every T = 0) or "ortho" ([0/90]s IM7/8552)
  std::string shape;  // "cube" or "plate"
  int nx = 0, ny = 0, nz = 0;
  double radius = 0.5;   // spacing 2R = 1 (mm): lattice index = coordinate - 0.5
  double strain = 1e-3;  // nominal strain between the two face layers
  double tolerance = 1e-6;
  std::size_t target = 0;  // requested particle count the dimensions were derived from
  std::string name() const {
    return material + "_" + shape + "_" + std::to_string(nx) + "x" + std::to_string(ny) + "x" +
           std::to_string(nz);
  }
  std::size_t sites() const { return static_cast<std::size_t>(nx) * ny * nz; }
  double pull() const {
    return strain * (nx - 1) * 2.0 * radius;
  }  // x displacement of the x+ layer
};

/// Cube for the Cauchy material, [0/90]s plate (nx = ny ≈ 3 nz) for the orthotropic one.
SceneSpec make_spec(const std::string& material, std::size_t target, double strain,
                    double tolerance) {
  SceneSpec s;
  s.material = material;
  s.target = target;
  s.strain = strain;
  s.tolerance = tolerance;
  const double n = static_cast<double>(target);
  if (material == "cauchy") {
    s.shape = "cube";
    const int m = std::max(3, static_cast<int>(std::lround(std::cbrt(n))));
    s.nx = s.ny = s.nz = m;
  } else {
    s.shape = "plate";
    // nz = 4 p (p layers per ply), nx = ny = sqrt(N / nz), nx ≈ 3 nz.
    const int p = std::max(1, static_cast<int>(std::lround(std::cbrt(n / 9.0) / 4.0)));
    s.nz = 4 * p;
    s.nx = s.ny = std::max(3, static_cast<int>(std::lround(std::sqrt(n / s.nz))));
  }
  return s;
}

std::string fmt(double v) {
  std::ostringstream o;
  o << std::setprecision(17) << v;
  return o.str();
}

std::string scene_json(const SceneSpec& s) {
  const double h = 2.0 * s.radius;
  std::ostringstream j;
  j << "{\n  \"title\": \"bench " << s.name() << "\",\n  \"units\": \"mm-N-MPa\",\n";
  // The plain lattice (docs/theory.md), as the peer models it and docs/performance.md measured.
  j << "  \"lattice\": { \"radius\": " << fmt(s.radius) << ", \"surface_correction\": \"off\" },\n";
  if (s.material == "cauchy") {
    j << "  \"materials\": { \"iso\": { \"E\": 1000, \"nu\": 0.25 } },\n";
    j << "  \"laminate\": { \"plies\": [ { \"material\": \"iso\", \"angle\": 0, \"thickness\": "
      << fmt(s.nz * h) << " } ] },\n";
  } else {
    j << "  \"materials\": { \"IM7/8552\": { \"E1\": 171420, \"E2\": 9080, \"E3\": 9080, \"G12\": "
         "5290, "
         "\"G13\": 5290, \"G23\": 3500, \"nu12\": 0.32, \"nu13\": 0.32, \"nu23\": 0.30 } },\n";
    const double t = (s.nz / 4) * h;
    j << "  \"laminate\": { \"plies\": [";
    const int angles[4] = {0, 90, 90, 0};
    for (int p = 0; p < 4; ++p)
      j << (p ? ", " : " ") << "{ \"material\": \"IM7/8552\", \"angle\": " << angles[p]
        << ", \"thickness\": " << fmt(t) << " }";
    j << " ] },\n";
  }
  j << "  \"specimen\": { \"length\": " << fmt(s.nx * h) << ", \"width\": " << fmt(s.ny * h)
    << " },\n";
  j << "  \"boundary\": [\n"
    << "    { \"name\": \"left\",  \"region\": { \"face\": \"x-\", \"layers\": 1 }, \"fix\": "
       "[\"x\", \"y\", \"z\"] },\n"
    << "    { \"name\": \"right\", \"region\": { \"face\": \"x+\", \"layers\": 1 }, "
       "\"displacement\": { \"x\": "
    << fmt(s.pull()) << " }, \"fix\": [\"y\", \"z\"] }\n  ],\n";
  j << "  \"loading\": { \"increments\": 1 },\n";
  j << "  \"solver\": { \"tolerance\": " << fmt(s.tolerance)
    << ", \"max_iterations\": 2000000 },\n";
  j << "  \"output\": { \"directory\": \"bench-unused\", \"vtk_every\": 0, \"checkpoint_every\": 0 "
       "}\n}\n";
  return j.str();
}

// ---------------------------------------------------------------------------------------------
// STREAM-like bandwidth (McCalpin's copy and triad; bytes counted as STREAM does: no
// write-allocate traffic).

struct StreamResult {
  int threads = 0;
  double copy_median = 0, copy_best = 0, triad_median = 0, triad_best = 0;  // bytes/s
};

StreamResult stream(std::size_t n, int threads, int reps) {
  omp_set_num_threads(threads);
  std::vector<double> a(n), b(n), c(n);
  const auto m = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < m; ++i) {
    a[i] = 1.0;
    b[i] = 2.0;
    c[i] = 0.0;
  }
  std::vector<double> tc, tt;
  const double scalar = 3.0;
  double* pa = a.data();
  double* pb = b.data();
  double* pc = c.data();
  for (int r = 0; r < reps + 1; ++r) {
    auto t0 = Clock::now();
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < m; ++i) pc[i] = pa[i];
    const double t_copy = seconds_since(t0);
    t0 = Clock::now();
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < m; ++i) pa[i] = pb[i] + scalar * pc[i];
    const double t_triad = seconds_since(t0);
    if (r > 0) {  // the first pass is a warm-up
      tc.push_back(t_copy);
      tt.push_back(t_triad);
    }
  }
  volatile double sink = a[n / 2] + c[n / 3];
  (void)sink;
  const double bytes_copy = 16.0 * static_cast<double>(n),
               bytes_triad = 24.0 * static_cast<double>(n);
  StreamResult s;
  s.threads = threads;
  s.copy_median = bytes_copy / median(tc);
  s.copy_best = bytes_copy / minimum(tc);
  s.triad_median = bytes_triad / median(tt);
  s.triad_best = bytes_triad / minimum(tt);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Traffic model of one force evaluation (both passes), in bytes.
//
// Minimum ("every neighbour's data is still in cache", the lattice ordering makes this nearly
// true: a particle's partners lie within ±1 sheet of the slowest axis):
//   pass 1 (shell sums), per particle: u_i (24) + ply_i (1) + row_begin (4) + write S,W (32);
//                        per bond end : neighbour (4) + direction (1) + state (1).
//   pass 2 (forces),     per particle: u_i (24) + ply_i (1) + row_begin (4) + S,W_i (32) + write f
//   (24);
//                        per bond end : neighbour (4) + direction (1) + state (1).
// i.e. 61 + 85 = 146 B per particle + 2 x 6 = 12 B per bond end (~362 B per interior particle
// with 18 ends). Writes are counted once (no write-allocate), as STREAM counts them.
// Upper ("no reuse of neighbour data"): add per bond end u_j (24) in pass 1 and u_j (24) +
// S,W_j (32) + ply_j (1) in pass 2 = 81 B per bond end.
struct Traffic {
  double minimum = 0, no_reuse = 0;
};

// Cauchy material (every T = 0): pass 1 is skipped and pass 2 reads no shell sums, only the zero
// fill of S, W (32 B per particle) remains: 24 + 1 + 4 + 24 + 32 = 85 B per particle + 6 B per bond
// end; no_reuse adds u_j (24) + ply_j (1) per bond end.
Traffic force_traffic(std::size_t particles, std::size_t bond_ends, bool nonlocal) {
  const double n = static_cast<double>(particles), e = static_cast<double>(bond_ends);
  Traffic t;
  if (nonlocal) {
    t.minimum = n * (24 + 1 + 4 + 32) + e * 6 + n * (24 + 1 + 4 + 32 + 24) + e * 6;
    t.no_reuse = t.minimum + e * (24 + 24 + 32 + 1);
  } else {
    t.minimum = n * (24 + 1 + 4 + 24 + 32) + e * 6;
    t.no_reuse = t.minimum + e * (24 + 1);
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
// Force-evaluation timing.

struct ForceTiming {
  int threads = 0;
  int reps = 0;
  double total_median = 0, total_min = 0, pass1_median = 0,
         pass2_median = 0;  // seconds per evaluation
  double foreign_load = 0;  // cores used by other processes meanwhile
  double cpu_median = 0;    // thread CPU seconds per evaluation (1 thread only, else 0)
};

ForceTiming time_forces(const lpm::forces::LatticeView& view, const std::vector<double>& u,
                        std::vector<double>& sums, std::vector<double>& f, int threads,
                        int min_reps, int max_reps, double seconds_budget) {
  omp_set_num_threads(threads);
  const bool nonlocal = view.constants->nonlocal;
  // One force evaluation as the solver runs it: both passes (each timed on its own), or, when every
  // T = 0, internal_forces as a whole (it skips pass 1). Returns {pass 1, pass 2} seconds.
  auto one = [&]() -> std::pair<double, double> {
    auto t = Clock::now();
    if (!nonlocal) {
      lpm::forces::internal_forces(view, u.data(), sums.data(), f.data());
      return {0.0, seconds_since(t)};
    }
    lpm::forces::compute_shell_sums(view, u.data(), sums.data());
    const double a = seconds_since(t);
    t = Clock::now();
    lpm::forces::compute_internal_forces(view, u.data(), sums.data(), f.data());
    return {a, seconds_since(t)};
  };
  // Warm-up (page faults, thread pool start) and a first estimate of the cost (the same calls as
  // the timed loop, so instruction counts per call are exact: bench/profile.py).
  one();
  const auto first = one();
  const double estimate = std::max(first.first + first.second, 1e-6);
  const int reps = std::clamp(static_cast<int>(seconds_budget / estimate), min_reps, max_reps);
  std::vector<double> p1, p2, tot, cpu;
  const CpuSnapshot c0 = cpu_snapshot();
  for (int r = 0; r < reps; ++r) {
    const double cpu0 = thread_cpu_seconds();
    const auto [a, b] = one();
    cpu.push_back(thread_cpu_seconds() - cpu0);
    p1.push_back(a);
    p2.push_back(b);
    tot.push_back(a + b);
  }
  ForceTiming t;
  t.foreign_load = foreign_load(c0, cpu_snapshot());
  t.threads = threads;
  t.reps = reps;
  t.total_median = median(tot);
  t.total_min = minimum(tot);
  t.pass1_median = median(p1);
  t.pass2_median = median(p2);
  t.cpu_median = threads == 1 ? median(cpu) : 0.0;
  return t;
}

/// A displacement field that exercises the kernel like a real state: a homogeneous strain plus
/// a small deterministic perturbation (so no bond is exactly at rest).
std::vector<double> test_displacement(const lpm::app::Model& model) {
  const std::size_t n = model.particles.size();
  std::vector<double> u(3 * n);
  const double h = model.grid.spacing();
  for (std::size_t i = 0; i < n; ++i) {
    const double* x = &model.particles.position[3 * i];
    for (int a = 0; a < 3; ++a) {
      const double wobble = 1e-4 * h * std::sin(0.37 * static_cast<double>(i) + 1.3 * a);
      u[3 * i + a] = 1e-3 * x[a] + (a == 0 ? 2e-4 * x[1] : 0.0) + wobble;
    }
  }
  return u;
}

// ---------------------------------------------------------------------------------------------
// Fields for the LAMMPS comparison: a packed little-endian binary file, one record per particle
// in lpm-dr's particle order: int32 i, j, k (lattice site), float64 ux, uy, uz (36 bytes).

void write_field(const std::string& path, const lpm::app::Model& model,
                 const std::vector<double>& u) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + path);
  const std::size_t n = model.particles.size();
  std::vector<char> buffer(36 * n);
  for (std::size_t i = 0; i < n; ++i) {
    char* rec = &buffer[36 * i];
    std::memcpy(rec, &model.particles.site[3 * i], 12);
    std::memcpy(rec + 12, &u[3 * i], 24);
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  if (!out) throw std::runtime_error("short write to " + path);
}

// ---------------------------------------------------------------------------------------------

std::vector<std::size_t> parse_sizes(const std::string& text) {
  std::vector<std::size_t> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    const double v = std::stod(item);
    if (v >= 1) out.push_back(static_cast<std::size_t>(v));
  }
  return out;
}

std::vector<int> parse_ints(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(std::stoi(item));
  }
  return out;
}

std::vector<std::string> parse_words(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

bool contains(const std::vector<std::size_t>& v, std::size_t x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

struct Options {
  std::vector<std::size_t> sizes, relax_sizes, field_sizes;
  std::vector<std::string> materials, methods;
  std::vector<int> threads, relax_threads;
  int min_reps = 5, max_reps = 50;
  double seconds_per_timing = 1.0;
  double tolerance = 1e-6, field_tolerance = 1e-11, strain = 1e-3;
  std::size_t stream_mib = 256;
  int stream_reps = 10;
  double wait_quiet = 0;
  std::string json_path, field_dir;
  std::int64_t max_iterations = 2000000;
};

}  // namespace

int main(int argc, char** argv) {
  cxxopts::Options cli("bench_lpm",
                       "lpm-dr performance harness: force kernel, memory, bandwidth, relaxation");
  // clang-format off
  cli.add_options()
    ("sizes", "particle counts for the force/memory benchmark (comma list, e.g. 1e4,1e5)", cxxopts::value<std::string>()->default_value("1e4,3e4,1e5"))
    ("relax-sizes", "particle counts for which relaxation to equilibrium is timed", cxxopts::value<std::string>()->default_value("1e4,3e4"))
    ("field-sizes", "Cauchy sizes for which an extra tight-tolerance relaxation is run and its field written", cxxopts::value<std::string>()->default_value("1e4"))
    ("materials", "cauchy and/or ortho", cxxopts::value<std::string>()->default_value("cauchy,ortho"))
    ("methods", "relaxation methods to time: adr and/or newton_pcg (the first one writes the fields)", cxxopts::value<std::string>()->default_value("adr,newton_pcg"))
    ("threads", "thread counts for the force timing", cxxopts::value<std::string>()->default_value("1,2"))
    ("relax-threads", "thread counts for the relaxation timing", cxxopts::value<std::string>()->default_value("1,2"))
    ("reps", "maximum repetitions per force timing (median reported)", cxxopts::value<int>()->default_value("50"))
    ("min-reps", "minimum repetitions per force timing", cxxopts::value<int>()->default_value("5"))
    ("seconds", "time budget per force timing (sets the repetitions between min-reps and reps)", cxxopts::value<double>()->default_value("1.0"))
    ("tolerance", "relaxation tolerance (relative residual)", cxxopts::value<double>()->default_value("1e-6"))
    ("field-tolerance", "tolerance of the tight relaxation for the field comparison", cxxopts::value<double>()->default_value("1e-11"))
    ("strain", "nominal strain of the loaded block", cxxopts::value<double>()->default_value("1e-3"))
    ("max-iterations", "relaxation iteration limit", cxxopts::value<std::int64_t>()->default_value("2000000"))
    ("stream-mib", "MiB per STREAM array (3 arrays)", cxxopts::value<std::size_t>()->default_value("256"))
    ("stream-reps", "STREAM repetitions", cxxopts::value<int>()->default_value("10"))
    ("field-dir", "write equilibrium displacement fields of the Cauchy relaxations here", cxxopts::value<std::string>()->default_value(""))
    ("wait-quiet", "before each multi-threaded measurement wait up to this many seconds for the other processes to use < 0.25 cores", cxxopts::value<double>()->default_value("0"))
    ("json", "write results as JSON to this file", cxxopts::value<std::string>()->default_value(""))
    ("h,help", "this help");
  // clang-format on
  Options opt;
  try {
    auto r = cli.parse(argc, argv);
    if (r.count("help")) {
      std::cout << cli.help() << "\n";
      return 0;
    }
    opt.sizes = parse_sizes(r["sizes"].as<std::string>());
    opt.relax_sizes = parse_sizes(r["relax-sizes"].as<std::string>());
    opt.field_sizes = parse_sizes(r["field-sizes"].as<std::string>());
    opt.materials = parse_words(r["materials"].as<std::string>());
    opt.threads = parse_ints(r["threads"].as<std::string>());
    opt.methods = parse_words(r["methods"].as<std::string>());
    for (const auto& m : opt.methods)
      if (m != "adr" && m != "newton_pcg")
        throw std::invalid_argument("--methods: unknown method '" + m + "'");
    opt.relax_threads = parse_ints(r["relax-threads"].as<std::string>());
    opt.max_reps = r["reps"].as<int>();
    opt.min_reps = std::min(r["min-reps"].as<int>(), opt.max_reps);
    opt.seconds_per_timing = r["seconds"].as<double>();
    opt.tolerance = r["tolerance"].as<double>();
    opt.field_tolerance = r["field-tolerance"].as<double>();
    opt.strain = r["strain"].as<double>();
    opt.max_iterations = r["max-iterations"].as<std::int64_t>();
    opt.stream_mib = r["stream-mib"].as<std::size_t>();
    opt.stream_reps = r["stream-reps"].as<int>();
    opt.field_dir = r["field-dir"].as<std::string>();
    opt.json_path = r["json"].as<std::string>();
    opt.wait_quiet = r["wait-quiet"].as<double>();
    for (const auto& m : opt.materials)
      if (m != "cauchy" && m != "ortho")
        throw std::invalid_argument("--materials: unknown material '" + m + "'");
    // Every relaxation size is also a force/memory size.
    for (auto s : opt.relax_sizes)
      if (!contains(opt.sizes, s)) opt.sizes.push_back(s);
    for (auto s : opt.field_sizes)
      if (!contains(opt.sizes, s)) opt.sizes.push_back(s);
    std::sort(opt.sizes.begin(), opt.sizes.end());
  } catch (const std::exception& e) {
    std::cerr << "bench_lpm: " << e.what() << "\n" << cli.help() << "\n";
    return 2;
  }

  std::cout.setf(std::ios::unitbuf);  // progress shows through `| tee`
  json out;
  out["tool"] = "bench_lpm";
  out["version"] = LPM_VERSION;
  out["max_threads"] = omp_get_max_threads();
  out["tolerance"] = opt.tolerance;
  out["strain"] = opt.strain;
  out["traffic_model"] =
      "minimum bytes per force evaluation (both passes) = 146 B per particle + 12 B per bond end. "
      "Pass 1: u_i 24 + "
      "ply_i 1 + row_begin 4 + write S,W 32 = 61 B per particle; pass 2: u_i 24 + ply_i 1 + "
      "row_begin 4 + S,W_i 32 + "
      "write f 24 = 85 B per particle; each pass per bond end: neighbour 4 + direction 1 + state 1 "
      "= 6 B. Neighbours' "
      "u, S, W, ply are assumed to be cache hits (lattice order); writes counted once (no "
      "write-allocate), like "
      "STREAM. no_reuse model adds 81 B per bond end (u_j in both passes, S,W_j and ply_j in pass "
      "2). Cauchy "
      "material (every T = 0, pass 1 skipped): 85 B per particle (u_i, ply_i, row_begin, write f, "
      "zero fill of S,W) + "
      "6 B per bond end; no_reuse adds 25 B per bond end (u_j, ply_j).";

  // STREAM first, on a quiet heap.
  const std::size_t stream_n = opt.stream_mib * (std::size_t{1} << 20) / sizeof(double);
  std::vector<StreamResult> streams;
  std::vector<double> stream_load;
  for (int t : opt.threads) {
    if (t > 1 && opt.wait_quiet > 0) wait_until_quiet(opt.wait_quiet);
    const CpuSnapshot c0 = cpu_snapshot();
    streams.push_back(stream(stream_n, t, opt.stream_reps));
    stream_load.push_back(foreign_load(c0, cpu_snapshot()));
  }
  json js = json::array();
  std::cout << "STREAM-like bandwidth (" << opt.stream_mib << " MiB per array, " << opt.stream_reps
            << " repetitions; median / best, GB/s)\n";
  for (std::size_t si = 0; si < streams.size(); ++si) {
    const auto& s = streams[si];
    std::cout << "  threads " << s.threads << ": copy " << std::fixed << std::setprecision(1)
              << s.copy_median / 1e9 << " / " << s.copy_best / 1e9 << ", triad "
              << s.triad_median / 1e9 << " / " << s.triad_best / 1e9 << "  (background load "
              << std::setprecision(2) << stream_load[si] << " cores)\n";
    js.push_back({{"threads", s.threads},
                  {"foreign_load_cores", stream_load[si]},
                  {"copy_median_Bps", s.copy_median},
                  {"copy_best_Bps", s.copy_best},
                  {"triad_median_Bps", s.triad_median},
                  {"triad_best_Bps", s.triad_best}});
  }
  std::cout.unsetf(std::ios::floatfield);
  out["stream"] = js;
  auto stream_triad = [&](int threads) {
    for (const auto& s : streams)
      if (s.threads == threads) return s.triad_median;
    return 0.0;
  };

  json scenes = json::array();
  std::cout << "\n";
  std::cout << std::left << std::setw(30) << "scene" << std::right << std::setw(10) << "particles"
            << std::setw(11) << "bond ends" << std::setw(9) << "B/part" << std::setw(4) << "thr"
            << std::setw(10) << "ms/eval" << std::setw(9) << "ns/end" << std::setw(9) << "ns/part"
            << std::setw(8) << "pass1%" << std::setw(8) << "speedup" << std::setw(8) << "GB/s"
            << std::setw(8) << "%triad" << std::setw(6) << "bg"
            << "\n";
  for (const auto& material : opt.materials) {
    for (std::size_t size : opt.sizes) {
      const bool do_relax = contains(opt.relax_sizes, size);
      const bool do_field = material == "cauchy" && contains(opt.field_sizes, size);
      SceneSpec spec = make_spec(material, size, opt.strain, opt.tolerance);
      json sj;
      sj["name"] = spec.name();
      sj["material"] = spec.material;
      sj["shape"] = spec.shape;
      sj["target_particles"] = size;
      sj["grid"] = {spec.nx, spec.ny, spec.nz};
      sj["radius"] = spec.radius;
      sj["strain"] = spec.strain;
      sj["pull"] = spec.pull();
      sj["scene"] = scene_json(spec);

      // --- memory: build the model, then a solver ---------------------------------------------
      omp_set_num_threads(opt.threads.empty() ? 1 : opt.threads.back());
      const MemoryProbe m0 = probe_memory();
      const bool hwm_ok = reset_peak_rss();
      const auto t_build = Clock::now();
      lpm::app::Model model;
      try {
        model = lpm::app::build_model(
            lpm::config::parse_scene(scene_json(spec), spec.name() + ".json"));
      } catch (const std::exception& e) {
        std::cerr << "bench_lpm: " << spec.name() << ": " << e.what() << "\n";
        return 1;
      }
      const double build_seconds = seconds_since(t_build);
      const std::size_t hwm_build = proc_status_bytes("VmHWM");
      const MemoryProbe m1 = probe_memory();
      const std::size_t n = model.particles.size();
      const std::size_t ends = model.bonds.num_bond_ends();
      const auto view = model.view();
      // The memory probe measures an ADR solver; a Newton one is made when a method needs it.
      using lpm::config::SolverMethod;
      std::unique_ptr<lpm::solver::Solver> solver =
          lpm::solver::make_solver(SolverMethod::adr, view, model.boundary);
      std::unique_ptr<lpm::solver::Solver> newton_solver;
      std::vector<double> u(3 * n, 0.0);
      const MemoryProbe m2 = probe_memory();
      const double dn = static_cast<double>(n);
      json mem;
      mem["model_rss_per_particle"] = signed_diff(m1.rss, m0.rss) / dn;
      mem["model_heap_per_particle"] = signed_diff(m1.heap, m0.heap) / dn;
      mem["solver_rss_per_particle"] = signed_diff(m2.rss, m1.rss) / dn;
      mem["solver_heap_per_particle"] = signed_diff(m2.heap, m1.heap) / dn;
      mem["total_rss_per_particle"] = signed_diff(m2.rss, m0.rss) / dn;
      mem["total_heap_per_particle"] = signed_diff(m2.heap, m0.heap) / dn;
      mem["build_peak_rss_per_particle"] = hwm_ok ? signed_diff(hwm_build, m0.rss) / dn : -1.0;
      mem["estimate_per_particle"] = static_cast<double>(lpm::app::estimate_memory_bytes(n)) / dn;
      sj["memory"] = mem;
      sj["particles"] = n;
      sj["bond_ends"] = ends;
      sj["bonds"] = ends / 2;
      sj["build_seconds"] = build_seconds;
      sj["nonlocal"] = model.constants.nonlocal;
      {
        json k = json::array();
        for (const auto& p : model.plies) k.push_back({{"k", p.springs.k}, {"T", p.springs.T}});
        sj["ply_springs"] = k;
        sj["rest_length"] = {model.constants.rest_length[0], model.constants.rest_length[1]};
      }

      // --- force evaluation ----------------------------------------------------------------
      const Traffic traffic = force_traffic(n, ends, model.constants.nonlocal);
      sj["traffic_bytes_min"] = traffic.minimum;
      sj["traffic_bytes_no_reuse"] = traffic.no_reuse;
      {
        std::vector<double> uf = test_displacement(model);
        std::vector<double> sums(lpm::forces::kShellSumStride * n), f(3 * n);
        json ft = json::array();
        double t_one = 0;
        for (int threads : opt.threads) {
          const double waited =
              threads > 1 && opt.wait_quiet > 0 ? wait_until_quiet(opt.wait_quiet) : 0.0;
          const ForceTiming t = time_forces(view, uf, sums, f, threads, opt.min_reps, opt.max_reps,
                                            opt.seconds_per_timing);
          if (threads == 1) t_one = t.total_median;
          const double bw = traffic.minimum / t.total_median;
          const double triad = stream_triad(threads);
          json e{{"threads", t.threads},
                 {"reps", t.reps},
                 {"seconds_median", t.total_median},
                 {"seconds_min", t.total_min},
                 {"pass1_seconds_median", t.pass1_median},
                 {"pass2_seconds_median", t.pass2_median},
                 {"ns_per_bond_end", 1e9 * t.total_median / static_cast<double>(ends)},
                 {"ns_per_bond_end_min", 1e9 * t.total_min / static_cast<double>(ends)},
                 {"ns_per_bond", 2e9 * t.total_median / static_cast<double>(ends)},
                 {"ns_per_particle", 1e9 * t.total_median / dn},
                 {"achieved_Bps_min_model", bw},
                 {"achieved_Bps_no_reuse_model", traffic.no_reuse / t.total_median},
                 {"fraction_of_triad", triad > 0 ? bw / triad : 0.0},
                 {"speedup_vs_1_thread", t_one > 0 ? t_one / t.total_median : 0.0},
                 {"foreign_load_cores", t.foreign_load},
                 {"waited_for_quiet_seconds", waited}};
          if (threads == 1) {
            e["cpu_seconds_median"] = t.cpu_median;
            e["ns_per_bond_end_cpu"] = 1e9 * t.cpu_median / static_cast<double>(ends);
            e["ns_per_bond_cpu"] = 2e9 * t.cpu_median / static_cast<double>(ends);
          }
          ft.push_back(e);
          std::cout << std::left << std::setw(30) << spec.name() << std::right << std::setw(10) << n
                    << std::setw(11) << ends << std::setw(9)
                    << std::lround(mem["total_heap_per_particle"].get<double>()) << std::setw(4)
                    << threads << std::fixed << std::setprecision(3) << std::setw(10)
                    << 1e3 * t.total_median << std::setprecision(2) << std::setw(9)
                    << e["ns_per_bond_end"].get<double>() << std::setprecision(1) << std::setw(9)
                    << e["ns_per_particle"].get<double>() << std::setw(8)
                    << 100.0 * t.pass1_median / (t.pass1_median + t.pass2_median)
                    << std::setprecision(2) << std::setw(8)
                    << e["speedup_vs_1_thread"].get<double>() << std::setprecision(1)
                    << std::setw(8) << bw / 1e9 << std::setw(8)
                    << 100.0 * e["fraction_of_triad"].get<double>() << std::setw(6)
                    << t.foreign_load << "\n";
          std::cout.unsetf(std::ios::floatfield);
        }
        sj["force"] = ft;
      }

      // --- relaxation to equilibrium ----------------------------------------------------------
      if (do_relax || do_field) {
        json rj = json::array();
        auto run_relax = [&](const std::string& method, int threads, double tolerance,
                             const std::string& tag, bool write) {
          if (threads > 1 && opt.wait_quiet > 0) wait_until_quiet(opt.wait_quiet);
          omp_set_num_threads(threads);
          std::fill(u.begin(), u.end(), 0.0);
          lpm::solver::RelaxationSettings settings;
          settings.tolerance = tolerance;
          settings.max_iterations = opt.max_iterations;
          settings.progress_every = 0;
          if (method != "adr" && !newton_solver)
            newton_solver =
                lpm::solver::make_solver(SolverMethod::newton_pcg, view, model.boundary);
          auto& relaxer = method == "adr" ? *solver : *newton_solver;
          const std::int64_t evals0 = relaxer.force_evaluations();
          const CpuSnapshot c0 = cpu_snapshot();
          const double cpu0 = thread_cpu_seconds();
          const auto t0 = Clock::now();
          lpm::solver::RelaxationStats st;
          bool failed = false;
          std::string error;
          try {
            st = relaxer.relax(u, 1.0, settings);
          } catch (const std::exception& e) {
            failed = true;
            error = e.what();
          }
          const double wall = seconds_since(t0);
          const double cpu_seconds = thread_cpu_seconds() - cpu0;
          const double background = foreign_load(c0, cpu_snapshot());
          const std::int64_t evals = relaxer.force_evaluations() - evals0;
          // Reaction on the pulled face (x) from the solver's internal force at equilibrium.
          double reaction = 0;
          for (const auto& g : model.boundary.groups)
            if (g.name == "right")
              for (auto p : g.members)
                reaction -= relaxer.internal_force()[3 * static_cast<std::size_t>(p)];
          double umax = 0;
          for (double x : u) umax = std::max(umax, std::abs(x));
          json e{{"threads", threads},
                 {"method", method},
                 {"tag", tag},
                 {"tolerance", tolerance},
                 {"iterations", st.iterations},
                 {"force_evaluations", evals},
                 {"seconds", wall},
                 {"seconds_per_iteration", evals > 0 ? wall / static_cast<double>(evals) : 0.0},
                 {"residual", st.residual},
                 {"reference", st.reference},
                 {"relative_residual", st.reference > 0 ? st.residual / st.reference : 0.0},
                 {"converged", st.converged && !failed},
                 {"reaction_x", reaction},
                 {"max_abs_u", umax},
                 {"foreign_load_cores", background},
                 {"newton_steps", st.newton_steps},
                 {"fell_back_to_adr", st.fell_back_to_adr}};
          if (threads == 1) e["cpu_seconds"] = cpu_seconds;
          if (evals > 0) {
            // Force evaluations timed right after the relaxation, same threads and state: the
            // solver's own share of an iteration, paired so that background drift mostly cancels.
            std::vector<double> sums(lpm::forces::kShellSumStride * n), f(3 * n);
            const ForceTiming ft = time_forces(view, u, sums, f, threads, 3, 50, 0.3);
            const double per_iteration = wall / static_cast<double>(evals);
            e["force_seconds_paired"] = ft.total_median;
            e["solver_overhead_paired"] = per_iteration / ft.total_median - 1.0;
            // Method-agnostic cost: the solve in units of one force evaluation's time (Newton-PCG's
            // tangent products are not counted as force evaluations by the solver).
            e["force_eval_equivalents"] = wall / ft.total_median;
          }
          if (failed) e["error"] = error;
          if (write && !opt.field_dir.empty()) {
            const std::string path = opt.field_dir + "/" + spec.name() + "_" + tag + ".bin";
            write_field(path, model, u);
            e["field_file"] = path;
          }
          std::cout << "  relax " << spec.name() << " " << method << " [" << tag << "] threads "
                    << threads << ": " << st.iterations << " iterations, " << evals
                    << " force evaluations, " << std::setprecision(4) << wall
                    << " s, relative residual " << e["relative_residual"].get<double>()
                    << (e["converged"].get<bool>() ? "" : "  NOT CONVERGED")
                    << "  (background load " << std::setprecision(2) << background << " cores)\n";
          return std::make_pair(e, u);
        };
        for (std::size_t mi = 0; mi < opt.methods.size() && do_relax; ++mi) {
          std::vector<double> first_u;
          for (std::size_t ti = 0; ti < opt.relax_threads.size(); ++ti) {
            // Fields (for LAMMPS) from the first method only.
            auto [e, uu] = run_relax(opt.methods[mi], opt.relax_threads[ti], opt.tolerance, "tol",
                                     mi == 0 && ti == 0 && material == "cauchy");
            if (ti == 0) {
              first_u = uu;
            } else {
              // docs/cli.md: results do not depend on the thread count.
              e["bitwise_equal_to_first_thread_count"] = (uu == first_u);
            }
            rj.push_back(e);
          }
        }
        if (do_field) {
          auto [e, uu] = run_relax(opt.methods.empty() ? "adr" : opt.methods.front(),
                                   opt.relax_threads.empty() ? 1 : opt.relax_threads.front(),
                                   opt.field_tolerance, "tight", true);
          rj.push_back(e);
        }
        sj["relax"] = rj;
      }
      scenes.push_back(sj);
      solver.reset();
      newton_solver.reset();
    }
  }
  out["scenes"] = scenes;
  if (!opt.json_path.empty()) {
    std::ofstream f(opt.json_path, std::ios::trunc);
    f << std::setw(1) << out << "\n";
    if (!f) {
      std::cerr << "bench_lpm: cannot write " << opt.json_path << "\n";
      return 1;
    }
  }
  return 0;
}
