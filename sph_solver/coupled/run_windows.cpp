// The workpiece's side of each coupling window of a coupled run: the SPH steps and the message,
// the tool's answer, the books, the heat budget, the rows, frames and progress of a window.
#include "run_windows.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "cosim/core/errors.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/progress_channel.hpp"
#include "cosim/core/units.hpp"
#include "cosim/io/summary_json.hpp"

namespace cosim::sph::coupled {

namespace {

// [s] between probe rows: the scene's, else 200 rows over the run.
double probe_interval(const RunParts& parts) {
  const double end_time = double(parts.coupled.windows) * parts.coupled.window_length;
  return parts.config.output.interval > 0 ? parts.config.output.interval : end_time / 200;
}

}  // namespace

RunWindows::RunWindows(const RunParts& parts, RunTally& tally, TemperatureRange& temperature_range,
                       const HostParticles& initial)
    : parts_(parts),
      tally_(tally),
      temperature_range_(temperature_range),
      gauge_(parts.definition, initial),
      workpiece_initial_(parts.solver.energies()),
      budget_on_(budget_applies(parts.config)),
      tool_temperature_(parts.definition.node_count(), parts.definition.initial_temperature),
      frames_(parts.config.output.frame_interval, parts.config.output.frame_interval),
      probes_(probe_interval(parts), probe_interval(parts)),
      last_progress_(WallClock::now()) {
  const double* v = parts.definition.velocity;
  const double speed = std::hypot(v[0], v[1]);
  cutting_direction_[0] = speed > 0 ? v[0] / speed : 1.0;
  cutting_direction_[1] = speed > 0 ? v[1] / speed : 0.0;
  tally_.books.initial_mechanical = workpiece_initial_.kinetic + workpiece_initial_.elastic;
  if (!budget_on_)
    spdlog::warn(
        "the heat budget is not checked in this run: a [[sph.boundary]] prescribes a nonzero "
        "velocity, whose work no energy book holds (docs/stability.md)");
}

coupling::WorkpieceToTool RunWindows::advance(std::int64_t k) {
  const CoupledConfig& coupled = parts_.coupled;
  Solver<double>& solver = parts_.solver;
  ContactDriver& driver = parts_.driver;
  const std::vector<double> used = tool_temperature_;
  const auto start = WallClock::now();
  const double end = double(k + 1) * coupled.window_length;
  const bool frame_at_end = frames_.due(end) || k + 1 == coupled.windows;
  // The window's steps: the fixed step, or, where a particle has outrun what it allows, as many
  // equal smaller steps as the stable step asks (Solver::advance_to lands on the end).
  solver.record_plastic_strain_rate(frame_at_end);
  const std::int64_t steps_before = solver.step_count();
  try {
    solver.advance_to(end);
  } catch (const NumericalError& error) {
    throw NumericalError("window " + std::to_string(k) + " (" +
                         with_unit(double(k) * coupled.window_length, "s") + " .. " +
                         with_unit(end, "s") + "): " + error.what());
  }
  solver.record_plastic_strain_rate(false);
  const contact::NearList& listed = driver.contact.near_list();
  tally_.contact_list_builds = listed.builds();
  tally_.contact_listed_mean = listed.mean_size();
  tally_.contact_listed_largest = listed.largest_size();
  const std::int64_t taken = solver.step_count() - steps_before;
  if (taken > coupled.window_steps && tally_.windows_with_smaller_steps++ == 0)
    spdlog::warn(
        "window {}: {} steps instead of {}: the fastest particle moves at {}, faster than the "
        "fixed SPH step of {} allows (its stable step is {}); such windows are counted in "
        "summary.json",
        k, taken, coupled.window_steps, with_unit(solver.last_max_speed(), "m/s"),
        with_unit(parts_.config.numerics.max_dt, "s"), with_unit(solver.dt(), "s"));
  tally_.solver_seconds += seconds_since(start);
  const double tolerance = 1e-9 * coupled.window_length;
  if (std::abs(driver.accumulator.accumulated_time() - coupled.window_length) > tolerance)
    throw InternalError("coupled: window " + std::to_string(k) + " accumulated " +
                        with_unit(driver.accumulator.accumulated_time(), "s"));
  const contact::ToolMotion m = driver.motion(end);
  coupling::WorkpieceToTool loads = driver.accumulator.finish_window(
      std::uint64_t(k), double(k) * coupled.window_length, m.position);
  loads.length = coupled.window_length;
  const contact::ContactForces& f = driver.accumulator.window_forces();
  const double* v = parts_.definition.velocity;
  Books& books = tally_.books;
  books.tool_work += ((f.normal_x + f.friction_x) * v[0] + (f.normal_y + f.friction_y) * v[1]) *
                     coupled.window_length;
  books.friction_heat += driver.accumulator.window_friction_heat();
  books.interface.window_sent(k, loads);
  open_.emplace(k, std::make_pair(WindowOut{loads, f}, used));
  return loads;
}

void RunWindows::take_result(std::int64_t k, const coupling::ToolToWorkpiece& result) {
  tool_temperature_ = result.boundary_temperature;
  parts_.driver.set_tool_temperature(tool_temperature_);
  // The maximum principle from here on: the temperatures that drive the workpiece (its initial
  // and held ones, the tool's initial one and every one it has sent) bound every later
  // temperature (the heat given back is spread within it: ContactDriver). Anchored to the
  // driving temperatures, not to the particles' own: an excursion within one window's slack is
  // not carried into the next.
  if (!tool_temperature_.empty()) {
    const auto [coolest, hottest] =
        std::minmax_element(tool_temperature_.begin(), tool_temperature_.end());
    temperature_range_.widen(*coolest, *hottest);
    TemperatureRange range = parts_.solver.temperature_range();
    range.lowest = temperature_range_.lowest;
    range.highest = temperature_range_.highest;
    parts_.solver.set_temperature_range(range);
  }
  tally_.books.interface.result_taken(k, result);
}

void RunWindows::complete(std::int64_t k, double wait_s) {
  const auto window = open_.find(k);
  book(k, wait_s, window->second.first, window->second.second);
  open_.erase(window);
}

// `out`: the window's message and forces; `temperatures_used`: the tool temperatures it was
// computed with (for the interface temperatures).
void RunWindows::book(std::int64_t k, double wait_s, const WindowOut& out,
                      const std::vector<double>& temperatures_used) {
  Solver<double>& solver = parts_.solver;
  ContactDriver& driver = parts_.driver;
  Books& books = tally_.books;
  // The workpiece's books of the answered windows, before returns, against the tool's.
  take_returned_heat(solver, driver);
  if (parts_.coupled.conservative) driver.pending_return = books.interface.defect(driver.returned);
  books.interface.heat_returned = driver.returned;
  const Energies now = solver.energies();
  books.workpiece = {
      now.kinetic - workpiece_initial_.kinetic, now.elastic - workpiece_initial_.elastic,
      now.plastic_work - workpiece_initial_.plastic_work, now.thermal - workpiece_initial_.thermal};
  books.removed = solver.statistics().removed_energy;
  books.body_force_work = workpiece_initial_.body_force_potential - now.body_force_potential -
                          books.removed.body_force_potential;
  const coupling::InterfaceDefinition& d = parts_.definition;
  const double position_x = d.initial_position[0] + d.velocity[0] * solver.time();
  const ParticleView<double> p = solver.view();
  const double peak = *std::max_element(tool_temperature_.begin(), tool_temperature_.end());
  const double lowest = *std::min_element(tool_temperature_.begin(), tool_temperature_.end());
  parts_.record.window(k, solver.time(), gauge_.cut_length(position_x), position_x, out.forces,
                       cutting_direction_, books, wait_s,
                       interface_temperatures(d, out.loads, temperatures_used), peak, lowest,
                       reduce_min(parts_.backend, p.temperature, p.count),
                       reduce_max(parts_.backend, p.temperature, p.count));
  guard_heat_budget(k);
  solver.keep_state();
  tally_.windows_done = k + 1;
  write_outputs(k, position_x);
  if (seconds_since(last_progress_) > 1.0 || k + 1 == parts_.coupled.windows)
    report_progress_line(k, position_x, peak);
}

// The first law (HeatBudget): else the state of the last window that passed is written.
void RunWindows::guard_heat_budget(std::int64_t k) {
  const HeatBudget budget = heat_budget(tally_.books, parts_.config.taylor_quinney);
  if (!budget_on_ || !budget.exceeded()) return;
  Solver<double>& solver = parts_.solver;
  tally_.state_past_last_good = true;
  const HostParticles host = solver.to_host();
  std::size_t hottest = 0;
  for (std::size_t i = 1; i < host.size(); ++i)
    if (!(host.temperature[i] <= host.temperature[hottest])) hottest = i;
  throw NumericalError(
      "window " + std::to_string(k) + " (t = " + with_unit(solver.time(), "s") +
      "): the heat made " + with_unit(budget.heat_made, "J/m") + " exceeds the energy put in, " +
      with_unit(budget.energy_in, "J/m") + " (the tool's work " +
      with_unit(budget.tool_work, "J/m") + ", the body force's " +
      with_unit(budget.body_force_work, "J/m") + ", the kinetic and elastic energy at t = 0 " +
      with_unit(budget.initial_mechanical, "J/m") + "), by more than " +
      with_unit(budget.allowed() - budget.energy_in, "J/m") +
      " (5% of it): a numerical failure (the first law); the hottest particle is id " +
      (host.size() ? std::to_string(host.id[hottest]) + " at (" + with_unit(host.x[hottest], "m") +
                         ", " + with_unit(host.y[hottest], "m") + ") at " +
                         with_unit(host.temperature[hottest], "K")
                   : std::string("none")) +
      "; the state at t = " + with_unit(solver.kept_time(), "s") +
      ", the last that passed, is written as particles_last_good.vtu");
}

// The frames and probes due after window k (the chip measured at each frame).
void RunWindows::write_outputs(std::int64_t k, double position_x) {
  Solver<double>& solver = parts_.solver;
  const bool last = k + 1 == parts_.coupled.windows;
  const bool frame = frames_.due(solver.time()) || last, probe = probes_.due(solver.time());
  if (!frame && !probe) return;
  const HostParticles host = solver.to_host();
  if (probe || last) parts_.particles.write_probes(solver.time(), host);
  if (frame) {
    const coupling::InterfaceDefinition& d = parts_.definition;
    parts_.particles.write_frame(solver.time(), host);
    parts_.record.chip(solver.time(), gauge_.cut_length(position_x), host,
                       {position_x, d.initial_position[1] + d.velocity[1] * solver.time()});
  }
  frames_.passed(solver.time());
  probes_.passed(solver.time());
}

// The progress line (the log, and the launcher's own channel: the log may carry partner text).
void RunWindows::report_progress_line(std::int64_t k, double position_x, double peak) {
  const Solver<double>& solver = parts_.solver;
  const double elapsed = seconds_since(parts_.wall_start);
  const double done = double(k + 1) / double(parts_.coupled.windows);
  const contact::CuttingForces forces = parts_.record.last_forces();
  const std::string fields = fmt::format(
      "time_s={:.4e} steps={} steps_per_s={:.0f} eta_s={:.0f} "
      "cut_length_mm={:.4f} Fc_N_per_mm={:.2f} Fp_N_per_mm={:.2f} tool_peak_K={:.1f} "
      "removed={}",
      solver.time(), solver.step_count(), double(solver.step_count()) / elapsed,
      elapsed * (1 - done) / done, 1e3 * gauge_.cut_length(position_x), 1e-3 * forces.cutting,
      1e-3 * forces.passive, peak, solver.statistics().removed_particles);
  spdlog::info("progress {}", fields);
  report_progress(fields);
  parts_.record.flush();
  parts_.particles.flush();
  last_progress_ = WallClock::now();
}

void RunWindows::close() {
  ContactDriver& driver = parts_.driver;
  if (!parts_.coupled.conservative || driver.pending_return == 0) return;
  Solver<double>& solver = parts_.solver;
  driver.closing = true;
  solver.step();
  driver.closing = false;
  take_returned_heat(solver, driver);
  tally_.books.interface.heat_returned = driver.returned;
  tally_.books.workpiece.thermal = solver.energies().thermal - workpiece_initial_.thermal;
}

void write_run_summary(nlohmann::json& summary, const std::string& status,
                       const Solver<double>& solver, const CoupledConfig& coupled,
                       const RunTally& tally, const CutRecord& record,
                       WallClock::time_point wall_start, const std::string& out_dir) {
  const SolverStatistics& st = solver.statistics();
  const Books& books = tally.books;
  summary["status"] = status;
  if (status == "completed") summary["exit_code"] = 0;
  summary["particles"] = solver.particle_count();
  summary["removed_particles"] = st.removed_particles;
  summary["neighbour_builds"] = st.neighbour_builds;
  summary["neighbour_search_share"] =
      tally.solver_seconds > 0 ? st.neighbour_seconds / tally.solver_seconds : 0.0;
  summary["near_list_refreshes"] = st.near_refreshes;
  summary["near_list_fallbacks"] = st.near_fallbacks;
  summary["lanes_per_particle"] = st.lanes_per_particle;
  summary["contact_list_builds"] = tally.contact_list_builds;
  summary["contact_listed_particles_mean"] = tally.contact_listed_mean;
  summary["contact_listed_particles_max"] = tally.contact_listed_largest;
  summary["steps"] = solver.step_count();
  summary["windows"] = coupled.windows;
  summary["windows_completed"] = tally.windows_done;
  summary["last_complete_window"] =
      tally.windows_done > 0 ? nlohmann::json(tally.windows_done - 1) : nlohmann::json(nullptr);
  summary["windows_with_smaller_steps"] = tally.windows_with_smaller_steps;
  summary["window_steps"] = coupled.window_steps;
  summary["window_length_s"] = coupled.window_length;
  summary["end_time_s"] = solver.time();
  summary["wall_time_s"] = seconds_since(wall_start);
  summary["solver_time_s"] = tally.solver_seconds;
  summary["exchange_wait_s"] = tally.exchange_seconds;
  summary["exchange_wait_per_window_s"] =
      tally.windows_done ? tally.exchange_seconds / double(tally.windows_done) : 0.0;
  summary["time_per_step_s"] =
      tally.solver_seconds / double(std::max<std::int64_t>(1, solver.step_count()));
  summary["last_window_cutting_force_N_per_m"] = record.last_forces().cutting;
  summary["last_window_passive_force_N_per_m"] = record.last_forces().passive;
  summary["energy"] = {
      {"heat_out_of_workpiece_J_per_m", books.interface.heat_out_of_workpiece},
      {"friction_heat_to_tool_J_per_m", books.interface.friction_heat_to_tool},
      {"heat_into_tool_J_per_m", books.interface.heat_into_tool},
      {"heat_returned_to_workpiece_J_per_m", books.interface.heat_returned},
      {"book_difference_J_per_m", books.interface.book_difference()},
      {"workpiece_thermal_change_J_per_m", books.workpiece.thermal},
      {"tool_internal_change_J_per_m", books.interface.tool_change},
      {"total_change_J_per_m", books.workpiece.thermal + books.interface.tool_change},
      {"conservative", coupled.conservative}};
  summary["results"] = record.results(books);
  io::write_json_file((std::filesystem::path(out_dir) / "summary.json").string(), summary);
}

}  // namespace cosim::sph::coupled
