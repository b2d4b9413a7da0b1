#include "lpm/app/simulation.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <type_traits>

#include "lpm/core/error.hpp"
#include "lpm/core/memory.hpp"
#include "lpm/core/reduce.hpp"
#include "lpm/solver/boomeramg.hpp"

namespace lpm::app {

namespace {
std::string format_seconds(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.1fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s) / 3600,
                  (static_cast<int>(s) % 3600) / 60);
  return buf;
}
}  // namespace

namespace {
solver::Stencil factor_stencil(const Model& model) {
  return model.scene.solver.factor_stencil == config::FactorStencil::local
             ? solver::Stencil::local
             : solver::Stencil::tangent;
}
// The factor's memory limit (solver::FactorSettings::memory_limit_bytes = 0): half the available
// memory, or none when that cannot be read.
double factor_memory_limit() {
  const double available = static_cast<double>(core::available_memory_bytes());
  return available > 0 ? 0.5 * available : std::numeric_limits<double>::infinity();
}
// The factor's exact size from its symbolic analysis (the ordering runs; no numeric work).
solver::FactorEstimate factor_estimate(const Model& model) {
  solver::SparseCholesky factor;
  return factor.analyze(solver::stiffness_pattern(model.view(), factor_stencil(model)));
}
}  // namespace

std::string describe_solver(const Model& model) {
  const auto& s = model.scene.solver;
  solver::require_method_built(s.method);
  const bool automatic = s.method == config::SolverMethod::automatic;
  const auto method = resolve_solver_method(s.method, model);
  std::ostringstream out;
  out << "solver: " << config::solver_method_name(s.method);
  if (automatic) out << " -> " << config::solver_method_name(method);
  if (method == config::SolverMethod::newton_amg) {
    out << ": BoomerAMG V-cycle of the "
        << (factor_stencil(model) == solver::Stencil::local ? "local" : "tangent")
        << "-stencil stiffness";
    if (automatic && solver::sparse_factor_available())
      out << " (the sparse factor would not fit in half the available memory)";
    out << "\n";
    return out.str();
  }
  if (method != config::SolverMethod::newton_factor) {
    out << (automatic ? " (this build has neither a sparse factor nor hypre)" : "") << "\n";
    return out.str();
  }
  const auto est = factor_estimate(model);
  const double limit = factor_memory_limit();
  out.precision(3);
  out << ": factor of " << est.dofs << " DOFs (" << est.ordering << " ordering) "
      << est.factor_bytes / 1e6 << " MB = "
      << est.factor_bytes / std::max(1.0, static_cast<double>(model.particles.size())) / 1e3
      << " kB per particle, " << est.flops / 1e9 << " GFlop per factorisation";
  if (est.factor_bytes > limit)
    out << "; exceeds the limit of " << limit / 1e6 << " MB (half the available memory): the run "
        << "will use adr";
  out << "\n";
  return out.str();
}

config::SolverMethod resolve_solver_method(config::SolverMethod method, const Model& model) {
  if (method != config::SolverMethod::automatic) return method;
  const bool factor = solver::sparse_factor_available(), amg = solver::boomeramg_available();
  // A distributed run's part (docs/distributed.md, "Newton-AMG"): the factor is not distributed,
  // so BoomerAMG when the build has hypre, else ADR.
  if (!model.global_index.empty())
    return amg ? config::SolverMethod::newton_amg : config::SolverMethod::adr;
  // The symbolic analysis only when its answer can change the choice.
  const auto estimate = factor && amg ? factor_estimate(model) : solver::FactorEstimate{};
  return choose_automatic(factor, amg, estimate, factor_memory_limit());
}

config::SolverMethod choose_automatic(bool factor_built, bool amg_built,
                                      const solver::FactorEstimate& factor, double memory_limit) {
  using config::SolverMethod;
  if (!factor_built) return amg_built ? SolverMethod::newton_amg : SolverMethod::adr;
  if (!amg_built) return SolverMethod::newton_factor;
  const double per_dof = factor.factor_bytes / std::max<double>(1.0, double(factor.dofs));
  return factor.factor_bytes <= memory_limit && per_dof <= kAmgBeyondFactorBytesPerDof
             ? SolverMethod::newton_factor
             : SolverMethod::newton_amg;
}

void copy_run_state(const RunState& from, RunState& to, bool arrays) {
  RunState::for_each_field([&](const auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    auto& target = to.*field.member;
    if constexpr (std::is_arithmetic_v<T>) {
      target = from.*field.member;
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      if (arrays)
        target = from.*field.member;  // into the existing buffer
      else
        T().swap(target);
    } else if constexpr (std::is_same_v<T, std::vector<output::HistoryRow>>) {
      // history rows: kept by the callers (only ever appended, or truncated by an undo)
    } else if constexpr (std::is_same_v<T, solver::PreconditionerBasis>) {
      if (arrays)
        target = from.*field.member;
      else
        target = T{};
    } else {
      static_assert(output::kUnhandledFieldType<T>, "copy_run_state: unknown field type");
    }
  });
}

Simulation::Simulation(Model& model, RunOptions options)
    : model_(model),
      options_(std::move(options)),
      solver_(solver::make_solver(resolve_solver_method(model.scene.solver.method, model),
                                  model.view(), model.boundary)),
      breaker_(model.scene.failure.enabled ? model.bonds.num_bond_ends() : 0),
      shared_{options_.collective, model.global_index.empty() ? nullptr : model.global_index.data(),
              model.particles.num_owned,
              std::max(model.particles.num_owned, model.num_with_shell_sums)} {
  const std::size_t dofs = 3 * model.particles.size();
  state_.displacement.assign(dofs, 0.0);
  state_.displacement_before.assign(dofs, 0.0);
  if (model.scene.failure.enabled) {
    failure::check_failure_data(failure_inputs(model));
    critical_ = critical_stretches(model);
    saved_bond_state_.resize(model.bonds.num_bond_ends());
    shell_scratch_.resize(forces::kShellSumStride * model.particles.size());
    // Pieces cut loose from the start are frozen from the start, as after a restart (restore()).
    solver_->set_frozen(failure::detached_particles(model.bonds, model.boundary, shared_));
  }
  copy_run_state(state_, saved_state_, /*arrays=*/true);
  // The loaded group: the first one with the largest non-zero prescription (displacement first).
  for (auto kind : {config::Prescription::displacement, config::Prescription::force}) {
    double best = 0;
    for (std::size_t g = 0; g < model.boundary.groups.size() && loaded_group_ < 0; ++g) {
      const auto& group = model.boundary.groups[g];
      for (int a = 0; a < 3; ++a) {
        if (group.prescription[a] == kind && std::abs(group.value[a]) > best) {
          best = std::abs(group.value[a]);
          loaded_axis_ = a;
        }
      }
      if (best > 0) loaded_group_ = static_cast<int>(g);
    }
    if (loaded_group_ >= 0) break;
  }
  if (options_.collective)
    solver_->equilibrium().set_collective(options_.collective, model.global_index.data());
  // Not in a distributed run (its region would reach ghosts; distributed_run refuses it when the
  // scene asks for it).
  if (model.scene.failure.enabled && model.scene.solver.local.enabled && !options_.collective) {
    const auto& spec = model.scene.solver.local;
    local_settings_.hops = spec.hops;
    local_settings_.growths = spec.growths;
    local_settings_.max_fraction = spec.max_fraction;
    local_settings_.reduction = spec.reduction;
    local_ = std::make_unique<solver::LocalRelaxation>(solver_->equilibrium());
  }
  tty_ = ::isatty(STDERR_FILENO) != 0;
  solver_->on_message = [this](const std::string& text) {
    if (options_.quiet) return;
    if (tty_) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "%s\n", text.c_str());
  };
}

void Simulation::restore(RunState state) {
  state_ = std::move(state);
  // The preconditioner the uninterrupted run had at this state, rebuilt at the first Newton step.
  if (!options_.collective) solver_->restore_preconditioner(state_.preconditioner);
  for (const auto& row : state_.history)
    peak_abs_load_ = std::max(peak_abs_load_, std::abs(loaded_force(row)));
  solver_->set_frozen(model_.scene.failure.enabled
                          ? failure::detached_particles(model_.bonds, model_.boundary, shared_)
                          : std::vector<std::uint8_t>{});
}

double Simulation::elapsed() const {
  return state_.wall_offset +
         std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double Simulation::group_size(std::size_t g) const {
  const auto members = static_cast<std::int64_t>(model_.boundary.groups[g].members.size());
  return static_cast<double>(options_.collective ? options_.collective->sum(members) : members);
}

double Simulation::loaded_force(const output::HistoryRow& row) const {
  if (loaded_group_ < 0) return 0.0;
  return row.force(static_cast<std::size_t>(loaded_group_), loaded_axis_);
}

output::HistoryRow Simulation::measure(int increment, double load_factor, std::int64_t iterations,
                                       double residual, std::int64_t broken_now) const {
  output::HistoryRow row;
  row.increment = increment;
  row.load_factor = load_factor;
  const auto& u = state_.displacement;
  const auto& f = solver_->internal_force();
  for (const auto& g : model_.boundary.groups) {
    // The members' values in member order, of every process in a distributed run (their owned
    // members in rank order are the global order): summed sequentially, the same bits.
    std::vector<double> values;
    values.reserve(6 * g.members.size());
    for (const auto p : g.members)
      for (const double* x : {&u[3 * p], &f[3 * p]}) values.insert(values.end(), x, x + 3);
    if (options_.collective) values = options_.collective->gather_in_order(values);
    std::array<double, 3> mean{0, 0, 0}, force{0, 0, 0};
    for (std::size_t m = 0; m < values.size(); m += 6)
      for (int a = 0; a < 3; ++a) {
        mean[a] += values[m + a];
        force[a] += values[m + 3 + a];
      }
    for (int a = 0; a < 3; ++a) {
      mean[a] /= static_cast<double>(values.size() / 6);
      if (g.distributed[a] && g.value[a] != 0.0) {
        // Non-uniform load: the load-weighted mean Σ f_i u_i / Σ f_i, so that (total force) × (this
        // displacement) is the external work, as for an evenly spread force (docs/config.md).
        double weighted = 0;
        for (const auto p : g.members)
          weighted += model_.boundary.applied_force[3 * p + a] * u[3 * p + a];
        mean[a] = weighted / g.value[a];
      }
      switch (g.prescription[a]) {
        case config::Prescription::displacement:
          force[a] = -force[a];
          break;  // reaction of the support
        case config::Prescription::force:
          force[a] = load_factor * g.value[a];
          break;
        case config::Prescription::none:
          break;  // force the rest of the body exerts on the group
      }
    }
    row.add_group(mean, force);
  }
  row.strain_energy = forces::strain_energy(model_.view(), u.data(), solver_->shell_sums().data(),
                                            options_.collective);
  const auto broken =
      failure::count_broken(model_.bonds, model_.particles.ply.data(), ply_angles(model_), shared_);
  row.broken_by_group = broken.by_group;
  row.broken_bonds = broken.total;
  row.bonds_broken_in_row = broken_now;
  row.iterations = iterations;
  row.residual = residual;
  return row;
}

void Simulation::record_row(output::HistoryRow row) {
  // External work: trapezoid between this and the previous converged state, over every
  // prescribed component (total reaction or applied force × mean displacement: every member of a
  // displacement group moves alike; for force groups the force is spread evenly), added term by
  // term to the running total.
  {
    // The unloaded state (zero displacement and force) precedes the first row.
    output::HistoryRow unloaded;
    unloaded.group_values.assign(row.group_values.size(), 0.0);
    const auto& prev = state_.history.empty() ? unloaded : state_.history.back();
    for (std::size_t g = 0; g < model_.boundary.groups.size(); ++g) {
      const auto& group = model_.boundary.groups[g];
      for (int a = 0; a < 3; ++a) {
        if (group.prescription[a] == config::Prescription::none) continue;
        state_.external_work += 0.5 * (row.force(g, a) + prev.force(g, a)) *
                                (row.displacement(g, a) - prev.displacement(g, a));
      }
    }
  }
  row.external_work = state_.external_work;
  row.released_energy = state_.released_energy;
  row.relaxation_loss = row.external_work - row.strain_energy - row.released_energy;
  row.wall_seconds = elapsed();
  state_.history.push_back(std::move(row));
}

void Simulation::progress_line(double load_factor, std::int64_t iterations, double residual,
                               bool final) {
  if (options_.quiet) return;
  const double t = elapsed();
  const int total = model_.scene.increments;
  const int increment = state_.increment;
  const double done = load_factor * total;
  const double eta = done > 1e-9 ? t / done * (total - done) : 0.0;
  const std::int64_t broken = state_.history.empty() ? 0 : state_.history.back().broken_bonds;
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "increment %d/%d  load %.4f  iterations %lld  residual %.2e  broken %lld  elapsed %s  ETA %s",
      increment, total, load_factor, static_cast<long long>(iterations), residual,
      static_cast<long long>(broken), format_seconds(t).c_str(), format_seconds(eta).c_str());
  if (tty_) {
    std::fprintf(stderr, "\r%-120s", buf);
  } else if (final) {
    std::fprintf(stderr, "%s\n", buf);
  }
  std::fflush(stderr);
}

void Simulation::fail_step(const std::string& message) {
  for (auto* observer : observers_) observer->step_failed(*this);
  throw RunError(message);
}

bool Simulation::broke_in_last_step() const {
  const auto& rows = state_.history;
  if (rows.empty()) return false;
  std::int64_t before = 0;
  for (auto row = rows.rbegin(); row != rows.rend(); ++row)
    if (row->load_factor != state_.lambda) {
      before = row->broken_bonds;
      break;
    }
  return rows.back().broken_bonds > before;
}

double Simulation::peak_since(std::size_t history_mark) const {
  double peak = peak_abs_load_;
  for (std::size_t r = history_mark; r < state_.history.size(); ++r)
    peak = std::max(peak, std::abs(loaded_force(state_.history[r])));
  return peak;
}

std::function<bool(const std::vector<double>&)> Simulation::post_peak_exit(
    std::size_t history_mark) const {
  const double frac = model_.scene.failure.stop_at_load_fraction;
  if (frac <= 0 || loaded_group_ < 0) return {};
  const auto& group = model_.boundary.groups[static_cast<std::size_t>(loaded_group_)];
  if (group.prescription[loaded_axis_] != config::Prescription::displacement) return {};
  const double peak = peak_since(history_mark);
  if (peak <= 0) return {};
  // "Clearly below": under half the stop level at a residual of 1e-3 (kEarlyExitTolerance).
  const double level = 0.5 * frac * peak;
  const int axis = loaded_axis_;
  const core::Collective* collective = options_.collective;
  return [&group, level, axis, collective](const std::vector<double>& f) {
    double reaction = 0;
    if (collective) {  // every process's members in member order: the same sum (measure())
      std::vector<double> values;
      for (const auto p : group.members)
        values.push_back(f[3 * static_cast<std::size_t>(p) + axis]);
      for (const double v : collective->gather_in_order(values)) reaction -= v;
      return std::abs(reaction) < level;
    }
    for (const auto p : group.members) reaction -= f[3 * static_cast<std::size_t>(p) + axis];
    return std::abs(reaction) < level;
  };
}

void Simulation::find_frozen() {
  frozen_ = failure::detached_particles(model_.bonds, model_.boundary, shared_);
  critical_masked_ = false;
  if (std::find(frozen_.begin(), frozen_.end(), std::uint8_t{1}) == frozen_.end()) return;
  masked_critical_ = critical_;
  for (std::size_t i = 0; i < frozen_.size(); ++i)
    if (frozen_[i])
      for (std::uint32_t b = model_.bonds.row_begin[i]; b < model_.bonds.row_begin[i + 1]; ++b)
        masked_critical_[b] = 0;
  critical_masked_ = true;
}

void Simulation::begin_step() {
  // Everything a sub-step changes, so it can be undone (cut-back) or abandoned (signal): the
  // state then is exactly the last accepted one, which is what a checkpoint stores. History rows
  // are only appended: the mark is enough.
  history_mark_ = state_.history.size();
  const bool failure = model_.scene.failure.enabled;
  if (failure) saved_bond_state_ = model_.bonds.state;
  copy_run_state(state_, saved_state_, /*arrays=*/true);
  // Frozen (detached) fragments keep their displacement: no warm-start extrapolation, and their
  // bonds do not break any more (a frozen-in stretch is no load: a loose piece would spring back).
  if (failure) find_frozen();
}

void Simulation::undo_step() {
  const bool failure = model_.scene.failure.enabled;
  if (failure) model_.bonds.state = saved_bond_state_;
  copy_run_state(saved_state_, state_, /*arrays=*/true);
  state_.history.resize(history_mark_);
  if (failure)
    solver_->set_frozen(failure::detached_particles(model_.bonds, model_.boundary, shared_));
}

void Simulation::warm_start(double lambda_target) {
  // Linear in the load factor between the last two converged states (the unloaded state counts):
  // exact for a linear response. Not for the Newton methods after a step in which bonds broke: the
  // difference of the states then holds the opening of new cracks, and extrapolating it puts loose
  // ligaments far from equilibrium (a residual above the reaction, 10^4 iterations to undo); from
  // the last equilibrium Newton's first step is the linear predictor itself (docs/solvers.md,
  // "Late rows"). The step the next extrapolation uses moves on either way.
  const double lambda = state_.lambda;
  if (lambda <= 0) return;
  auto& u = state_.displacement;
  auto& before = state_.displacement_before;
  const auto dofs = static_cast<std::ptrdiff_t>(u.size());
  const double ratio = !solver_->extrapolates_after_breaks() && broke_in_last_step()
                           ? 0.0
                           : (lambda_target - lambda) / (lambda - state_.lambda_before);
#pragma omp parallel for schedule(static) if (dofs > 3 * core::kParallelMinParticles)
  for (std::ptrdiff_t k = 0; k < dofs; ++k) {
    const double step = u[k] - before[k];
    before[k] = u[k];
    if (frozen_.empty() || !frozen_[k / 3]) u[k] += ratio * step;
  }
}

bool Simulation::relax_and_record(double lambda_target, const solver::RelaxationSettings& settings,
                                  std::int64_t broken_now, RowKind kind, bool replace_last) {
  auto progress = [&](std::int64_t it, double res) {
    progress_line(lambda_target, it, res, false);
  };
  // A divergence (RunError from the solver) names the increment and load factor, as a relaxation
  // that runs out of iterations does.
  const auto stats = [&] {
    try {
      return solver_->relax(state_.displacement, lambda_target, settings, progress);
    } catch (const RunError& e) {
      std::ostringstream msg;
      msg << "increment " << state_.increment << " (load factor " << lambda_target
          << "): " << e.what();
      fail_step(msg.str());
    }
  }();
  preconditioner_builds_ += stats.factorizations;
  if (stats.interrupted) return false;
  if (!stats.converged) {
    std::ostringstream msg;
    msg << "increment " << state_.increment << " (load factor " << lambda_target
        << ") did not converge in " << settings.max_iterations << " iterations (relative residual "
        << stats.residual / stats.reference << ", tolerance " << settings.tolerance
        << "); raise solver.max_iterations or use more increments";
    fail_step(msg.str());
  }
  std::int64_t iterations = stats.iterations + pending_local_iterations_;
  pending_local_iterations_ = 0;
  state_.total_iterations += iterations;
  if (replace_last) {
    // The same row, tightened: it keeps its bond changes and its iterations so far, and its
    // external work is added again from the row before it.
    const auto replaced = std::move(state_.history.back());
    state_.history.pop_back();
    state_.external_work = state_.history.empty() ? 0.0 : state_.history.back().external_work;
    broken_now = replaced.bonds_broken_in_row;
    iterations += replaced.iterations;
  }
  const double residual = stats.residual / stats.reference;
  record_row(measure(state_.increment, lambda_target, iterations, residual, broken_now));
  for (auto* observer : observers_) {
    if (replace_last)
      observer->row_replaced(*this);
    else
      observer->row_recorded(*this, kind);
  }
  progress_line(lambda_target, stats.iterations, residual, true);
  return true;
}

void Simulation::relax_locally(double lambda_target, const solver::RelaxationSettings& settings) {
  const auto seeds =
      failure::changed_particles(model_.bonds, row_bond_state_, model_.particles.num_owned);
  const auto stats =
      local_->relax(state_.displacement, lambda_target, seeds, settings, local_settings_);
  // The residual tests and the region's Newton and CG steps; the solver's relax() that follows
  // counts its own.
  pending_local_iterations_ = stats.global_evaluations + stats.newton_steps + stats.cg_iterations;
  auto& totals = local_totals_;
  ++totals.rows;
  totals.settled += stats.converged ? 1 : 0;
  totals.cg_iterations += stats.cg_iterations;
  totals.work += stats.work;
  totals.region_particles += static_cast<double>(stats.region_particles);
  totals.largest_region = std::max(totals.largest_region, stats.region_particles);
  if (std::getenv("LPM_DEBUG_LOCAL"))  // docs/solvers.md, "Local re-equilibration"
    std::fprintf(stderr,
                 "[local] seeds %zu regions %d particles %zu newton %lld cg %lld work %.3f "
                 "residual %.3e -> %.3e (tol %.1e) %s\n",
                 seeds.size(), stats.regions, stats.region_particles,
                 static_cast<long long>(stats.newton_steps),
                 static_cast<long long>(stats.cg_iterations), stats.work,
                 stats.start_residual / stats.reference, stats.residual / stats.reference,
                 settings.tolerance, stats.converged ? "settled" : "global");
}

Simulation::Outcome Simulation::break_cascade(double lambda_target,
                                              solver::RelaxationSettings& settings,
                                              bool allow_cut) {
  if (!model_.scene.failure.enabled) return Outcome::accepted;
  const auto& failure = model_.scene.failure;
  const auto view = model_.view();
  auto& u = state_.displacement;
  // The step overshot the onset of breaking: bisect so that bonds start to break at (close to)
  // the load where they reach their critical stretch.
  // The most critical bond's ratio at the current state: once here, then after each relaxation.
  auto most_critical = [&] {
    return failure::max_ratio(breaker_, view, u.data(), critical_in_use(), shared_);
  };
  double ratio = most_critical();
  if (allow_cut && ratio > 1.0 + failure.overshoot) return Outcome::cut_back;
  // Rows inside a cascade are relaxed to solver.cascade_tolerance; the cascade ends only where
  // a relaxation to the full tolerance finds nothing more to break (docs/solvers.md, "Cascade
  // tolerance"). The step's first row and its last are at the full tolerance.
  const double tight = settings.tolerance;
  const double loose = std::max(tight, model_.scene.solver.cascade_tolerance);
  bool last_row_loose = false;
  int rebalances = 0;
  while (true) {
    if (ratio < 1.0) {
      if (!last_row_loose) break;
      last_row_loose = false;
      ++tightened_rows_;
      if (!relax_and_record(lambda_target, settings, 0, RowKind::failure, true))
        return Outcome::interrupted;
      ratio = most_critical();
      continue;
    }
    // Too many re-equilibrations in one step: retry with a smaller step.
    if (rebalances >= failure.max_rebalances && allow_cut) return Outcome::cut_back;
    const double energy_before = state_.history.back().strain_energy;
    if (failure.remove_mechanisms || local_) row_bond_state_ = model_.bonds.state;
    auto result = failure::break_batch(breaker_, model_.bonds, failure.batch_fraction,
                                       failure.cleave, shared_);
    if (failure.remove_mechanisms)
      result.broken +=
          failure::remove_mechanisms(model_.bonds, model_.boundary, row_bond_state_, shared_);
    find_frozen();
    solver_->set_frozen(frozen_);
    // Energy released at fixed displacement by removing the bonds.
    forces::compute_shell_sums(view, u.data(), shell_scratch_.data());
    const double energy_after =
        forces::strain_energy(view, u.data(), shell_scratch_.data(), options_.collective);
    state_.released_energy += energy_before - energy_after;
    settings.early_exit = post_peak_exit(history_mark_);
    settings.tolerance = loose;
    if (local_) relax_locally(lambda_target, settings);
    const bool relaxed = relax_and_record(lambda_target, settings, result.broken, RowKind::failure);
    settings.tolerance = tight;
    if (!relaxed) return Outcome::interrupted;
    last_row_loose = loose > tight;
    ++rebalances;
    // Post-peak stop inside a cascade: the specimen has lost the given fraction of its peak.
    if (below_stop_fraction(peak_since(history_mark_))) break;
    ratio = most_critical();
  }
  return Outcome::accepted;
}

void Simulation::accept_step(double lambda_target) {
  state_.lambda_before = state_.lambda;
  state_.lambda = lambda_target;
  peak_abs_load_ = peak_since(history_mark_);
  if (below_stop_fraction(peak_abs_load_)) state_.finished = true;
  // The preconditioner is kept across steps: a checkpoint of this state stores what it was built
  // from (a distributed run refreshes it at every step start instead and stores none).
  if (!options_.collective) state_.preconditioner = solver_->preconditioner_basis();
}

bool Simulation::below_stop_fraction(double peak) const {
  const auto& failure = model_.scene.failure;
  const double frac = failure.stop_at_load_fraction;
  if (!failure.enabled || frac <= 0 || peak <= 0 || state_.history.empty()) return false;
  const auto& last = state_.history.back();
  return last.broken_bonds > 0 && std::abs(loaded_force(last)) < frac * peak;
}

Simulation::Outcome Simulation::advance(double lambda_target,
                                        const solver::RelaxationSettings& base_settings,
                                        bool allow_cut) {
  solver::RelaxationSettings settings = base_settings;
  // Post-peak floor: 10 % of the peak load spread over the loaded group (as a per-DOF norm).
  // Derived from the history so a restarted run uses the same value.
  if (loaded_group_ >= 0) {
    const double members = group_size(static_cast<std::size_t>(loaded_group_));
    settings.reference_floor = 0.1 * peak_abs_load_ / std::sqrt(members);
  }
  // An assembled preconditioner (factor, AMG) is kept across steps, rebuilt when CG needs many
  // iterations or the lattice has just lost its first bonds; a checkpoint stores its basis, so a
  // restarted run rebuilds the same one (docs/solvers.md, "When the factor is refreshed"). A
  // distributed run's checkpoint stores no basis (its per-DOF arrays would need the ghosts'
  // values and the slices of every partition): it starts every step from the step's state.
  solver_->refresh_preconditioner(options_.collective ? solver::RefreshPolicy::every_step
                                                      : solver::RefreshPolicy::kept);
  begin_step();
  warm_start(lambda_target);
  // Converge first, then break the most critical bond(s), re-relax at the same load, repeat
  // (docs/theory.md §8).
  const Outcome outcome = relax_and_record(lambda_target, settings, 0, RowKind::step)
                              ? break_cascade(lambda_target, settings, allow_cut)
                              : Outcome::interrupted;
  if (outcome != Outcome::accepted) {
    undo_step();
    return outcome;
  }
  accept_step(lambda_target);
  return Outcome::accepted;
}

RunSummary Simulation::summarize() const {
  RunSummary summary;
  // Summary quantities from the history (loaded group and component).
  if (loaded_group_ >= 0) {
    const auto group = static_cast<std::size_t>(loaded_group_);
    for (const auto& row : state_.history) {
      const double ux = row.displacement(group, loaded_axis_), F = row.force(group, loaded_axis_);
      if (std::abs(F) > std::abs(summary.peak_load)) {
        summary.peak_load = F;
        summary.peak_displacement = ux;
      }
      if (summary.initial_stiffness == 0 && ux != 0) summary.initial_stiffness = F / ux;
    }
  }
  summary.total_iterations = state_.total_iterations;
  summary.broken_bonds = state_.history.empty() ? 0 : state_.history.back().broken_bonds;
  summary.rows = static_cast<int>(state_.history.size());
  summary.wall_seconds = elapsed();
  summary.preconditioner_builds = preconditioner_builds_;
  return summary;
}

RunSummary Simulation::run() {
  start_ = std::chrono::steady_clock::now();
  const auto& scene = model_.scene;
  solver::RelaxationSettings settings;
  settings.tolerance = scene.solver.tolerance;
  settings.max_iterations = scene.solver.max_iterations;
  // A distributed run checks the stop only where every process agrees on it (below), never inside
  // a relaxation: a process that left its ADR loop early would leave the others waiting.
  settings.stop = options_.collective ? nullptr : options_.stop_signal;
  settings.early_exit_tolerance = 1e-3;
  settings.factor.stencil = scene.solver.factor_stencil == config::FactorStencil::local
                                ? solver::Stencil::local
                                : solver::Stencil::tangent;

  const double increment_size = 1.0 / scene.increments;
  const int max_cut = std::max(
      0,
      static_cast<int>(std::floor(std::log2(1.0 / scene.failure.min_increment_fraction) + 1e-9)));
  int stopped_by_signal = 0;
  try {
    for (auto* observer : observers_) observer->started(*this);
    while (state_.increment <= scene.increments && !state_.finished) {
      const double lambda_end = static_cast<double>(state_.increment) / scene.increments;
      // Sub-steps of one increment; cut back (bisection) when bond breaking cascades.
      while (state_.lambda < lambda_end - 1e-15) {
        const double step = increment_size / std::ldexp(1.0, state_.cut_level);
        const double target = std::min(lambda_end, state_.lambda + step);
        const auto outcome =
            advance(lambda_end - target < 1e-12 * increment_size ? lambda_end : target, settings,
                    state_.cut_level < max_cut);
        if (outcome == Outcome::interrupted) {
          stopped_by_signal = options_.stop_signal->load();
          break;
        }
        if (outcome == Outcome::cut_back) {
          ++state_.cut_level;
          for (auto* observer : observers_) observer->cut_back(*this);
          continue;
        }
        for (auto* observer : observers_) observer->step_accepted(*this);
        if (state_.finished) break;  // the load-drop stop
        if (state_.cut_level > 0 && state_.history.back().bonds_broken_in_row == 0)
          --state_.cut_level;
      }
      if (stopped_by_signal != 0) break;
      state_.cut_level = 0;
      ++state_.increment;
      const bool final = state_.increment > scene.increments || state_.finished;
      for (auto* observer : observers_) observer->increment_accepted(*this, final);
      if (options_.stop_signal) {
        int signal = options_.stop_signal->load();
        // Distributed: the largest signal number any process has seen (SIGTERM over SIGINT).
        if (options_.collective)
          signal = static_cast<int>(options_.collective->max(static_cast<double>(signal)));
        if (signal != 0) {
          stopped_by_signal = signal;
          break;
        }
      }
    }
    if (tty_ && !options_.quiet) std::fprintf(stderr, "\n");
    if (local_ && !options_.quiet && local_totals_.rows > 0) {
      const auto& t = local_totals_;
      const double rows = static_cast<double>(t.rows);
      std::fprintf(
          stderr,
          "local re-equilibration: %lld failure rows, %lld settled by it alone; mean "
          "region %.0f particles (%.2f %% of the lattice), largest %zu; local work %.1f "
          "lattice passes (%.2f per row)\n",
          static_cast<long long>(t.rows), static_cast<long long>(t.settled),
          t.region_particles / rows,
          100.0 * t.region_particles / rows / static_cast<double>(model_.particles.num_owned),
          t.largest_region, t.work, t.work / rows);
    }
    if (tightened_rows_ > 0 && !options_.quiet)
      std::fprintf(stderr, "cascade tolerance %.1e: %lld cascades ended by a relaxation to %.1e\n",
                   scene.solver.cascade_tolerance, static_cast<long long>(tightened_rows_),
                   scene.solver.tolerance);

    RunSummary summary = summarize();
    summary.stopped_by_signal = stopped_by_signal;
    for (auto* observer : observers_) {
      if (stopped_by_signal != 0)
        observer->interrupted(*this, summary);
      else
        observer->finished(*this, summary);
    }
    return summary;
  } catch (const RunError& e) {
    std::string message = e.what();
    for (auto* observer : observers_)
      if (const auto note = observer->run_failed(*this); !note.empty()) message += "\n" + note;
    throw RunError(message);
  }
}

}  // namespace lpm::app
