// BoomerAMG against the CHOLMOD factor as the preconditioner of CG on the LPM stiffness
// (docs/solvers.md, "BoomerAMG against the factor"). For the open-hole [0/90]s family of
// tools/bench_failure.py (n particle layers per ply), assemble the reference-geometry stiffness
// with the local and the tangent stencil (prescribed DOFs as identity rows, as the engine does) and
// precondition CG on the full tangent with (a) lpm's SparseCholesky of that matrix and (b) one
// hypre BoomerAMG V-cycle of it, in the same process on the same matrices so the ratios are fair on
// a shared machine. Reports factor and AMG set-up time and memory, the AMG complexities, the time
// of one preconditioner application, CG iterations and time to 1e-8, and the cost of one CG
// iteration in force evaluations. Measures only; never run by the test suite.
// Usage: bench_amg [--sizes 1,2] [--json FILE] [--max-factor-gb 8] [--max-factor-gflop X]
//                  [--settings NAME,...] [--stencils local,tangent] [--rhs load|broken-bond]
//                  [--crack]
#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "lpm/app/model.hpp"
#include "lpm/config/scene.hpp"
#include "lpm/solver/boomeramg.hpp"
#include "lpm/solver/hypre_runtime.hpp"
#include "lpm/solver/sparse_factor.hpp"
#include "lpm/solver/stiffness.hpp"

using namespace lpm;
using nlohmann::json;

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Heap bytes in use (malloc arenas + mmapped blocks): hypre and CHOLMOD allocate with malloc, so
// the difference across a set-up is the memory it keeps, independent of what glibc reuses.
double heap_bytes() {
  const struct mallinfo2 mi = mallinfo2();
  return double(mi.uordblks) + double(mi.hblkhd);
}

// The open-hole [0/90]s IM7/8552 family of tools/bench_failure.py (4 × 2 × 0.5 mm, hole 0.5 mm,
// R = 0.0625/n), without its failure and run blocks: only the stiffness is needed here.
std::string open_hole_scene(int n) {
  const double R = 0.0625 / n, h = 2 * R, W = 2.0, L = 4.0, T = 0.5;
  char text[2048];
  std::snprintf(text, sizeof text,
                R"({"units": "mm-N-MPa", "lattice": {"radius": %.17g, "surface_correction": "off"},
    "materials": {"IM7/8552": {"E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290,
      "G23": 3500, "nu12": 0.32, "nu13": 0.32, "nu23": 0.30}},
    "laminate": {"plies": [{"material": "IM7/8552", "angle": 0, "thickness": 0.125},
      {"material": "IM7/8552", "angle": 90, "thickness": 0.125},
      {"material": "IM7/8552", "angle": 90, "thickness": 0.125},
      {"material": "IM7/8552", "angle": 0, "thickness": 0.125}]},
    "specimen": {"length": %.17g, "width": %.17g,
      "cutouts": [{"type": "hole", "center": [%.17g, %.17g], "radius": 0.25}]},
    "boundary": [{"name": "left", "region": {"face": "x-"}, "fix": ["x"]},
      {"name": "pin_z", "region": {"box": [[0, 0, 0], [%.17g, %.17g, %.17g]]}, "fix": ["z"]},
      {"name": "pin_y", "region": {"box": [[0, %.17g, 0], [%.17g, %.17g, %.17g]]}, "fix": ["y"]},
      {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.06}}]})",
                R, L, W, L / 2, W / 2, h, W, h / 2, W / 2 - h, h, W / 2, T);
  return text;
}

using Apply = std::function<void(const double*, double*)>;

struct CgResult {
  int iterations = -1;  // -1: not converged within the limit
  double seconds = 0;
  double final_relative_residual = 0;
  int iterations_to_1e2 = -1, iterations_to_1e4 = -1, iterations_to_1e6 = -1;  // looser tolerances
};

// The CG part of a preconditioner's record (the same fields for AMG and the factor).
json cg_fields(const CgResult& cg, double seconds_per_force_evaluation) {
  const double per_iteration = cg.iterations > 0 ? cg.seconds / cg.iterations : 0;
  return {{"cg_iterations", cg.iterations},
          {"cg_s", cg.seconds},
          {"cg_relative_residual", cg.final_relative_residual},
          {"cg_iterations_to_1e-2", cg.iterations_to_1e2},
          {"cg_iterations_to_1e-4", cg.iterations_to_1e4},
          {"cg_iterations_to_1e-6", cg.iterations_to_1e6},
          {"s_per_iteration", per_iteration},
          {"force_evaluations_per_iteration", per_iteration / seconds_per_force_evaluation}};
}

// Preconditioned CG for K x = b from x = 0 to ‖r‖ ≤ tol ‖b‖ (the recursive residual), the same
// loop for every preconditioner so that only the preconditioner differs.
CgResult pcg(const solver::BlockSparseMatrix& K, const Apply& precondition,
             const std::vector<double>& b, double rel_tol, int max_iterations) {
  const std::size_t m = b.size();
  std::vector<double> r = b, z(m), p(m), q(m), x(m, 0.0);
  auto dot = [&](const std::vector<double>& a, const std::vector<double>& c) {
    double s = 0;
    for (std::size_t k = 0; k < m; ++k) s += a[k] * c[k];
    return s;
  };
  CgResult result;
  const double t0 = now();
  const double b_norm = std::sqrt(dot(b, b));
  precondition(r.data(), z.data());
  p = z;
  double rz = dot(r, z);
  for (int it = 1; it <= max_iterations; ++it) {
    K.multiply(p.data(), q.data());
    const double alpha = rz / dot(p, q);
    for (std::size_t k = 0; k < m; ++k) x[k] += alpha * p[k], r[k] -= alpha * q[k];
    result.final_relative_residual = std::sqrt(dot(r, r)) / b_norm;
    for (auto [tol, count] :
         {std::pair{1e-2, &result.iterations_to_1e2}, std::pair{1e-4, &result.iterations_to_1e4},
          std::pair{1e-6, &result.iterations_to_1e6}})
      if (*count < 0 && result.final_relative_residual < tol) *count = it;
    if (result.final_relative_residual < rel_tol) {
      result.iterations = it;
      break;
    }
    precondition(r.data(), z.data());
    const double rz_new = dot(r, z);
    for (std::size_t k = 0; k < m; ++k) p[k] = z[k] + rz_new / rz * p[k];
    rz = rz_new;
  }
  result.seconds = now() - t0;
  return result;
}

// Seconds per call of f, over at least `min_reps` calls and `min_seconds`.
double time_per_call(const std::function<void()>& f, int min_reps, double min_seconds) {
  int reps = 0;
  const double t0 = now();
  double elapsed = 0;
  while (reps < min_reps || elapsed < min_seconds) {
    f();
    ++reps;
    elapsed = now() - t0;
  }
  return elapsed / reps;
}

// One BoomerAMG configuration (solver/boomeramg.hpp says what every one shares).
struct AmgSettings {
  std::string name;
  int nodal = 0;          // 0: unknown-based coarsening; 4: nodal (row-sum norm of 3 × 3 blocks)
  int coarsen_type = 10;  // 10 HMIS, 8 PMIS
  double strong_threshold = 0.5;
  int aggressive_levels = 1;  // levels of aggressive coarsening (multipass interpolation there)
  int interp_max_elements = 4;
  bool rigid_body_modes = false;  // the 6 rigid-body modes as interpolation vectors (GM variant 2)
};

std::vector<AmgSettings> all_settings() {
  return {
      {"unknown-hmis-agg1", 0, 10, 0.5, 1, 4, false},
      {"unknown-pmis-agg1", 0, 8, 0.5, 1, 4, false},
      {"unknown-hmis-agg2", 0, 10, 0.5, 2, 4, false},
      {"unknown-hmis-noagg", 0, 10, 0.5, 0, 4, false},
      {"unknown-hmis-agg1-theta0.8", 0, 10, 0.8, 1, 4, false},
      {"nodal-hmis-agg1", 4, 10, 0.5, 1, 4, false},
      {"nodal-hmis-agg1-rbm", 4, 10, 0.5, 1, 4, true},
  };
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}

const char* stencil_name(solver::Stencil s) {
  return s == solver::Stencil::local ? "local" : "tangent";
}

json bench_size(int n, double max_factor_gb, double max_factor_gflop,
                const std::vector<AmgSettings>& settings,
                const std::vector<solver::Stencil>& stencils, bool broken_bond_rhs, bool cracked) {
  const double rel_tol = 1e-8;
  const int max_iterations = 2000;
  double t0 = now();
  auto model = app::build_model(config::parse_scene(open_hole_scene(n), "bench_amg"));
  const auto view = model.view();
  const std::size_t np = model.particles.size(), m = 3 * np;
  json out = {{"n", n}, {"particles", np}, {"dofs", m}, {"build_model_s", now() - t0}};
  std::fprintf(stderr, "n = %d: %zu particles, %zu DOFs\n", n, np, m);

  if (cracked) {
    // --crack: a transverse matrix crack through both 90° plies (plies 1 and 2) across the whole
    // width at the hole's centre plane x = 2 mm: every bond between two 90° particles that
    // crosses the plane is broken, at both ends. The 0° plies bridge it, as after the first
    // cracks of a failure run; the stiffness is then that of a damaged lattice.
    std::size_t broken = 0;
    for (std::size_t i = 0; i < np; ++i)
      for (std::uint32_t e = model.bonds.row_begin[i]; e < model.bonds.row_begin[i + 1]; ++e) {
        const auto j = static_cast<std::size_t>(model.bonds.neighbour[e]);
        const bool inner_plies =
            (view.ply[i] == 1 || view.ply[i] == 2) && (view.ply[j] == 1 || view.ply[j] == 2);
        const double side_i = model.particles.position[3 * i] - 2.0;
        const double side_j = model.particles.position[3 * j] - 2.0;
        if (inner_plies && side_i * side_j < 0) model.bonds.state[e] = bonds::kBroken, ++broken;
      }
    out["cracked_bond_ends"] = broken;
  }
  out["cracked"] = cracked;

  std::vector<std::uint8_t> constrained(m);
  for (std::size_t k = 0; k < m; ++k) constrained[k] = model.boundary.dof_kind[k] != loading::kFree;

  // Right-hand side: the residual of the first Newton step of a load increment, the internal
  // forces when the prescribed DOFs are moved by a small fraction of their load (zero at the
  // prescribed DOFs, as the engine's Newton system has it). It is smooth and global: the hardest
  // content for a multilevel method, unlike a failure row's residual near one broken bond.
  std::vector<double> u(m, 0.0), shell_sums(forces::kShellSumStride * np), force(m);
  for (std::size_t k = 0; k < m; ++k)
    if (constrained[k]) u[k] = 1e-3 * model.boundary.prescribed_displacement[k];
  forces::internal_forces(view, u.data(), shell_sums.data(), force.data());
  std::vector<double> b(m);
  for (std::size_t k = 0; k < m; ++k) b[k] = constrained[k] ? 0.0 : force[k];
  if (broken_bond_rhs) {
    // --rhs broken-bond: what a failure row solves first. At equilibrium, removing one bond leaves
    // the residual of its tension alone, a force pair ±e on its two particles (unit size: only
    // the relative tolerance matters). The bond: the first of the particle nearest the hole's edge
    // at y = max, mid-thickness of the lower 90° ply, where the first transverse crack starts.
    const double target[3] = {2.0, 1.25 + 0.0625 / n, 0.1875};
    std::size_t best = 0;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < np; ++i) {
      double d2 = 0;
      for (int d = 0; d < 3; ++d)
        d2 += std::pow(model.particles.position[3 * i + d] - target[d], 2);
      if (d2 < best_d2) best_d2 = d2, best = i;
    }
    const std::size_t j = static_cast<std::size_t>(view.neighbour[view.row_begin[best]]);
    double e[3], length = 0;
    for (int d = 0; d < 3; ++d)
      e[d] = model.particles.position[3 * j + d] - model.particles.position[3 * best + d],
      length += e[d] * e[d];
    std::fill(b.begin(), b.end(), 0.0);
    for (int d = 0; d < 3; ++d) {
      const double component = e[d] / std::sqrt(length);
      if (!constrained[3 * best + d]) b[3 * best + d] = -component;
      if (!constrained[3 * j + d]) b[3 * j + d] = component;
    }
    out["rhs"] = "broken-bond";
    out["broken_bond"] = {best, j};
  } else {
    out["rhs"] = "load";
  }
  const double t_force = time_per_call(
      [&] { forces::internal_forces(view, u.data(), shell_sums.data(), force.data()); }, 10, 1.0);
  out["force_evaluation_s"] = t_force;

  t0 = now();
  auto K_full = solver::stiffness_pattern(view, solver::Stencil::tangent);
  solver::assemble_stiffness(view, nullptr, nullptr, constrained.data(), K_full);
  out["assemble_tangent_s"] = now() - t0;
  std::vector<double> y(m);
  out["tangent_product_s"] = time_per_call([&] { K_full.multiply(b.data(), y.data()); }, 10, 1.0);
  std::fprintf(stderr, "  force evaluation %.4f s, assembled tangent product %.4f s\n", t_force,
               out["tangent_product_s"].get<double>());

  // Rigid-body modes of the reference positions (about the centroid), for the AMG settings that
  // use them as interpolation vectors; zero at constrained DOFs, whose rows are the identity.
  double centre[3] = {0, 0, 0};
  for (std::size_t i = 0; i < np; ++i)
    for (int d = 0; d < 3; ++d) centre[d] += model.particles.position[3 * i + d] / double(np);

  for (auto stencil : stencils) {
    json cases = json::array();
    const solver::BlockSparseMatrix* K_pre = &K_full;
    solver::BlockSparseMatrix K_local;
    if (stencil == solver::Stencil::local) {
      K_local = solver::stiffness_pattern(view, stencil);
      solver::assemble_stiffness(view, nullptr, nullptr, constrained.data(), K_local);
      K_pre = &K_local;
    }
    for (const auto& s : settings) {
      // A fresh matrix per setting, so the heap difference of each set-up is its own.
      const double heap_matrix_before = heap_bytes();
      solver::BoomerAmg amg;
      amg.set_matrix(*K_pre);
      const double hypre_matrix_bytes = heap_bytes() - heap_matrix_before;
      std::fprintf(stderr, "  %s AMG %s ...\n", stencil_name(stencil), s.name.c_str());
      solver::BoomerAmgOptions options;
      options.nodal = s.nodal;
      options.coarsen_type = s.coarsen_type;
      options.strong_threshold = s.strong_threshold;
      options.aggressive_levels = s.aggressive_levels;
      options.interp_max_elements = s.interp_max_elements;
      if (s.rigid_body_modes)
        for (int mode = 0; mode < 6; ++mode) {
          std::vector<double> v(m);
          for (std::size_t i = 0; i < np; ++i) {
            const double* x = &model.particles.position[3 * i];
            const double dx = x[0] - centre[0], dy = x[1] - centre[1], dz = x[2] - centre[2];
            double w[3] = {0, 0, 0};
            if (mode < 3) w[mode] = 1;
            if (mode == 3) w[1] = -dz, w[2] = dy;  // rotation about x
            if (mode == 4) w[0] = dz, w[2] = -dx;  // about y
            if (mode == 5) w[0] = -dy, w[1] = dx;  // about z
            for (int d = 0; d < 3; ++d) v[3 * i + d] = constrained[3 * i + d] ? 0.0 : w[d];
          }
          options.interpolation_vectors.push_back(std::move(v));
        }
      const double heap_before = heap_bytes();
      const int setup_error = amg.setup(options);
      const double amg_bytes = heap_bytes() - heap_before;
      const auto stats = amg.stats();
      const double t_setup = stats.setup_seconds;
      Apply vcycle = [&](const double* r, double* z) { amg.apply(r, z); };
      std::vector<double> z(m);
      const double t_vcycle = time_per_call([&] { vcycle(b.data(), z.data()); }, 3, 1.0);
      const auto cg = pcg(K_full, vcycle, b, rel_tol, max_iterations);
      cases.push_back({{"preconditioner", "boomeramg"},
                       {"settings", s.name},
                       {"nodal", s.nodal},
                       {"coarsen_type", s.coarsen_type == 10 ? "HMIS" : "PMIS"},
                       {"strong_threshold", s.strong_threshold},
                       {"aggressive_levels", s.aggressive_levels},
                       {"interp", "ext+i, max 4 per row"},
                       {"rigid_body_modes", s.rigid_body_modes},
                       {"setup_error", setup_error},
                       {"hypre_matrix_MB", hypre_matrix_bytes / 1e6},
                       {"matrix_nnz", stats.matrix_nonzeros},
                       {"setup_s", t_setup},
                       {"memory_MB", amg_bytes / 1e6},
                       {"levels", stats.levels},
                       {"operator_complexity", stats.operator_complexity},
                       {"grid_complexity", stats.grid_complexity},
                       {"apply_s", t_vcycle}});
      cases.back().update(cg_fields(cg, t_force));
      std::fprintf(stderr,
                   "    setup %.2f s, %.0f MB, %d levels, op. complexity %.2f, V-cycle %.4f s, "
                   "CG %d its %.2f s\n",
                   t_setup, amg_bytes / 1e6, stats.levels, stats.operator_complexity, t_vcycle,
                   cg.iterations, cg.seconds);
    }

    // CHOLMOD on the same matrix: refused before the numeric work when too big.
    json factor_case = {{"preconditioner", "cholmod"}};
    {
      solver::SparseCholesky factor;
      t0 = now();
      const auto est = factor.analyze(*K_pre);
      const double t_analyze = now() - t0;
      factor_case.update({{"ordering", est.ordering},
                          {"factor_nnz", est.factor_nonzeros},
                          {"factor_MB", est.factor_bytes / 1e6},
                          {"gflop", est.flops / 1e9},
                          {"analyze_s", t_analyze}});
      std::fprintf(stderr, "  %s CHOLMOD: factor %.0f MB, %.0f GFlop ...\n", stencil_name(stencil),
                   est.factor_bytes / 1e6, est.flops / 1e9);
      if (est.factor_bytes > max_factor_gb * 1e9 || est.flops > max_factor_gflop * 1e9) {
        factor_case["skipped"] = est.factor_bytes > max_factor_gb * 1e9
                                     ? "factor larger than --max-factor-gb"
                                     : "factorisation above --max-factor-gflop";
      } else {
        t0 = now();
        const bool ok = factor.factorize(*K_pre);
        const double t_factor = now() - t0;
        factor_case.update({{"factor_s", t_factor}, {"ok", ok}});
        if (ok) {
          Apply solve = [&](const double* r, double* z) { factor.solve(r, z); };
          std::vector<double> z(m);
          const double t_solve = time_per_call([&] { solve(b.data(), z.data()); }, 3, 1.0);
          const auto cg = pcg(K_full, solve, b, rel_tol, max_iterations);
          factor_case["apply_s"] = t_solve;
          factor_case.update(cg_fields(cg, t_force));
          std::fprintf(stderr, "    factor %.1f s, solve %.4f s, CG %d its %.2f s\n", t_factor,
                       t_solve, cg.iterations, cg.seconds);
        }
      }
    }
    cases.push_back(factor_case);
    out[std::string("preconditioner_") + stencil_name(stencil)] = cases;
  }
  return out;
}

void print_table(const json& sizes) {
  std::printf("%-3s %8s %8s %-7s %-28s %9s %9s %6s %9s %6s %10s %8s\n", "n", "particles", "DOFs",
              "stencil", "preconditioner", "setup s", "memory MB", "op.cx", "apply s", "CG its",
              "s/iter", "f-evals");
  for (const auto& size : sizes)
    for (const char* st : {"local", "tangent"}) {
      const auto key = std::string("preconditioner_") + st;
      if (!size.contains(key)) continue;
      for (const auto& c : size[key]) {
        const bool amg = c["preconditioner"] == "boomeramg";
        const std::string name = amg ? "amg " + c["settings"].get<std::string>() : "cholmod";
        auto num = [&](const char* k) { return c.contains(k) ? c[k].get<double>() : NAN; };
        const double setup = amg ? num("setup_s") : num("analyze_s") + num("factor_s");
        const double mem = amg ? num("memory_MB") : num("factor_MB");
        std::printf("%-3d %8zu %8zu %-7s %-28s %9.2f %9.0f %6.2f %9.4f %6.0f %10.4f %8.1f%s\n",
                    size["n"].get<int>(), size["particles"].get<std::size_t>(),
                    size["dofs"].get<std::size_t>(), st, name.c_str(), setup, mem,
                    amg ? num("operator_complexity") : NAN, num("apply_s"), num("cg_iterations"),
                    num("s_per_iteration"), num("force_evaluations_per_iteration"),
                    c.contains("skipped") ? "  (factor skipped)" : "");
      }
    }
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {1, 2};
  std::string json_path;
  double max_factor_gb = 8, max_factor_gflop = std::numeric_limits<double>::infinity();
  std::vector<AmgSettings> settings = all_settings();
  std::vector<solver::Stencil> stencils = {solver::Stencil::local, solver::Stencil::tangent};
  bool broken_bond_rhs = false, cracked = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const bool has_value = a + 1 < argc;
    if (arg == "--sizes" && has_value) {
      sizes.clear();
      for (const auto& s : split(argv[++a])) sizes.push_back(std::stoi(s));
    } else if (arg == "--json" && has_value) {
      json_path = argv[++a];
    } else if (arg == "--max-factor-gb" && has_value) {
      max_factor_gb = std::stod(argv[++a]);
    } else if (arg == "--max-factor-gflop" && has_value) {
      max_factor_gflop = std::stod(argv[++a]);
    } else if (arg == "--stencils" && has_value) {
      stencils.clear();
      for (const auto& name : split(argv[++a]))
        stencils.push_back(name == "local" ? solver::Stencil::local : solver::Stencil::tangent);
    } else if (arg == "--crack") {
      cracked = true;
    } else if (arg == "--rhs" && has_value) {
      broken_bond_rhs = std::string(argv[++a]) == "broken-bond";
    } else if (arg == "--settings" && has_value) {
      const auto names = split(argv[++a]);
      std::vector<AmgSettings> chosen;
      for (const auto& s : all_settings())
        for (const auto& name : names)
          if (s.name == name) chosen.push_back(s);
      settings = chosen;
    } else {
      std::fprintf(stderr,
                   "usage: bench_amg [--sizes 1,2] [--json FILE] [--max-factor-gb 8] "
                   "[--max-factor-gflop X] [--settings NAME,...] [--stencils local,tangent] "
                   "[--rhs load|broken-bond] [--crack]\nsettings:");
      for (const auto& s : all_settings()) std::fprintf(stderr, " %s", s.name.c_str());
      std::fprintf(stderr, "\n");
      return 2;
    }
  }
  // One thread for every kernel (forces, products, AMG, CHOLMOD's BLAS): the ratios are what
  // matter, and a shared 2-core machine gives no stable two-thread times.
  omp_set_num_threads(1);
  solver::HypreRuntime hypre_runtime(&argc, &argv);

  json results = json::array();
  for (int n : sizes) {
    results.push_back(bench_size(n, max_factor_gb, max_factor_gflop, settings, stencils,
                                 broken_bond_rhs, cracked));
    print_table(json::array({results.back()}));
    std::fflush(stdout);
  }

  if (!json_path.empty()) {
    // Merge into an existing file by n, so sizes measured in separate runs share one file.
    json doc = {{"threads", 1}, {"cg_relative_tolerance", 1e-8}, {"sizes", json::array()}};
    if (std::ifstream in(json_path); in) {
      try {
        doc = json::parse(in);
      } catch (const json::exception&) {
      }
    }
    json merged = json::array();
    for (const auto& old : doc["sizes"]) {
      bool replaced = false;
      for (const auto& fresh : results) replaced |= fresh["n"] == old["n"];
      if (!replaced) merged.push_back(old);
    }
    for (const auto& fresh : results) merged.push_back(fresh);
    std::sort(merged.begin(), merged.end(),
              [](const json& x, const json& y) { return x["n"] < y["n"]; });
    doc["sizes"] = merged;
    std::ofstream(json_path) << doc.dump(1) << "\n";
  }

  return 0;
}
