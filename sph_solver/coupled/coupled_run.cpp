// The coupled workpiece run: SPH windows between exchanges with the tool (the FEM partner or a
// rigid tool), in the serial explicit, parallel explicit (one window of lag) or sub-cycling
// scheme; both sides' energy books, the forces and the particle outputs per window
// (docs/coupling.md has the accounting, docs/cutting.md the outputs of a cut).
#include "coupled_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>

#include "contact_driver.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/progress_channel.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"
#include "cosim/coupling/window_scheme.hpp"
#include "cosim/io/output_folder.hpp"
#include "cosim/io/summary_json.hpp"
#include "cosim/sph/particle_outputs.hpp"
#include "cut_record.hpp"

namespace cosim::sph::coupled {

namespace fs = std::filesystem;

namespace {

// A window's message to the tool and the contact forces on the particles averaged over it.
struct WindowOut {
  coupling::WorkpieceToTool loads;
  contact::ContactForces forces;
};

// Times at which something is due, every `interval` from 0 (interval 0: never but at the end).
struct Cadence {
  double interval = 0, next = 0;
  Cadence(double every, double first) : interval(every), next(first) {}
  bool due(double time) const { return interval > 0 && time >= next * (1 - 1e-12); }
  void passed(double time) {
    while (interval > 0 && next <= time * (1 + 1e-12)) next += interval;
  }
};

// A tool that starts inside the workpiece would throw the particles it holds out at the penalty's
// kappa g_N / dt per step (the run stopped a few steps later on a particle that "moved more than
// half the skin"): refused at the door. A cut's derivation keeps it outside (cutting.gap >= 0).
constexpr double penetration_allowance = 0.01;  // [1] of the spacing: placement round-off

void refuse_initial_penetration(const contact::ContactModel& model, const Solver<double>& solver,
                                const HostParticles& initial, const contact::ToolMotion& motion,
                                double dx) {
  const ParticleView<double> p = solver.view();
  if (p.count == 0) return;
  DeviceArray<contact::ContactPoint> points(model.backend(), p.count);
  model.find_contacts(p.x, p.y, p.count, motion, points.data());
  const std::vector<contact::ContactPoint> host = points.to_host();
  std::size_t deepest = 0;
  for (std::size_t i = 1; i < host.size(); ++i)
    if (host[i].penetration() > host[deepest].penetration()) deepest = i;
  const double depth = host[deepest].penetration();
  if (!(depth > penetration_allowance * dx)) return;
  throw InputError(
      "tool.initial_position: the tool starts inside the workpiece: particle id " +
      std::to_string(initial.id[deepest]) + " at (" + with_unit(initial.x[deepest], "m") + ", " +
      with_unit(initial.y[deepest], "m") + ") lies " + with_unit(depth, "m") +
      " inside it (at most " + with_unit(penetration_allowance * dx, "m") +
      ", 1% of the spacing, is allowed); place the tool outside the particles (a [cutting] "
      "scene: cutting.gap >= 0)");
}

}  // namespace

int run_coupled(const Config& config, const CoupledConfig& coupled, ToolPartner& tool,
                const std::optional<coupling::CuttingPlan>& cut, const Backend& backend,
                const std::string& out_dir, std::uint64_t scene_hash) {
  if (config.precision != "double")
    throw InputError("sph.precision = \"" + config.precision +
                     "\": a run with a tool runs in double (the contact library's arrays)");
  const auto wall_start = WallClock::now();
  io::make_output_folder(out_dir);
  Solver<double> solver(config, backend);
  const double fixed_dt = config.numerics.max_dt;
  if (std::abs(solver.dt() - fixed_dt) > 1e-12 * fixed_dt)
    throw InputError("sph.time.max_dt = " + with_unit(fixed_dt, "s") +
                     " is above the solver's stability bound (dt = " + with_unit(solver.dt(), "s") +
                     "): a coupled window needs a fixed step, lower max_dt");

  nlohmann::json summary = io::summary_header("sph_solver", config.name, scene_hash);
  summary["mode"] = tool.rigid() ? "rigid_tool" : "workpiece_partner";
  summary["scheme"] = coupling::to_string(coupled.scheme);
  summary["backend"] = backend.description();
  summary["device"] = backend.device_name();
  summary["placement"] = io::placement_record(backend);
  summary["precision"] = config.precision;
  const HostParticles initial = solver.to_host();
  TemperatureRange temperature_range = solver.temperature_range();
  // Set when a guard finds the state itself past the last good one (the heat budget): the
  // state written on failure is then the kept one.
  bool state_past_last_good = false;
  ParticleOutputs particles(config, initial, out_dir);
  CutRecord record(out_dir, config.taylor_quinney, cut);
  std::int64_t windows_done = 0, windows_with_smaller_steps = 0;
  double exchange_seconds = 0, solver_seconds = 0;
  Books books;
  // The contact's near list (the particles its step visits), as of the last window.
  struct {
    std::int64_t builds = 0;
    double mean = 0;
    std::size_t largest = 0;
  } contact_list;
  // status: "completed", or the failure's (io::record_failure has set it with its reason).
  auto write_summary = [&](const std::string& status) {
    const SolverStatistics& st = solver.statistics();
    summary["status"] = status;
    if (status == "completed") summary["exit_code"] = 0;
    summary["particles"] = solver.particle_count();
    summary["removed_particles"] = st.removed_particles;
    summary["neighbour_builds"] = st.neighbour_builds;
    summary["neighbour_search_share"] =
        solver_seconds > 0 ? st.neighbour_seconds / solver_seconds : 0.0;
    summary["near_list_refreshes"] = st.near_refreshes;
    summary["near_list_fallbacks"] = st.near_fallbacks;
    summary["lanes_per_particle"] = st.lanes_per_particle;
    summary["contact_list_builds"] = contact_list.builds;
    summary["contact_listed_particles_mean"] = contact_list.mean;
    summary["contact_listed_particles_max"] = contact_list.largest;
    summary["steps"] = solver.step_count();
    summary["windows"] = coupled.windows;
    summary["windows_completed"] = windows_done;
    summary["last_complete_window"] =
        windows_done > 0 ? nlohmann::json(windows_done - 1) : nlohmann::json(nullptr);
    summary["windows_with_smaller_steps"] = windows_with_smaller_steps;
    summary["window_steps"] = coupled.window_steps;
    summary["window_length_s"] = coupled.window_length;
    summary["end_time_s"] = solver.time();
    summary["wall_time_s"] = seconds_since(wall_start);
    summary["solver_time_s"] = solver_seconds;
    summary["exchange_wait_s"] = exchange_seconds;
    summary["exchange_wait_per_window_s"] =
        windows_done ? exchange_seconds / double(windows_done) : 0.0;
    summary["time_per_step_s"] =
        solver_seconds / double(std::max<std::int64_t>(1, solver.step_count()));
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
    io::write_json_file((fs::path(out_dir) / "summary.json").string(), summary);
  };

  try {
    const coupling::InterfaceDefinition definition = tool.start();
    summary["partner"] = tool.name();
    summary["tool"] = tool.description();
    // A tool the contact cannot take (a bad geometry) is the partner's fault when it sent it.
    auto contact_model = [&] {
      try {
        return contact::ContactModel(backend, definition, coupled.contact);
      } catch (const InputError& error) {
        if (tool.rigid()) throw;
        throw PartnerError(std::string("the partner's interface definition: ") + error.what());
      }
    };
    const contact::ContactModel model = contact_model();
    ContactDriver driver(backend, model, definition, solver.particle_count());
    refuse_initial_penetration(model, solver, initial, driver.motion(0), config.dx);
    install_contact(solver, driver);
    // The maximum principle's range (Solver::set_temperature_range): the workpiece's own, the
    // tool's initial temperature and then those it sends; friction heat into the particles is a
    // source (the upper bound off).
    temperature_range.widen(definition.initial_temperature, definition.initial_temperature);
    const contact::ContactParameters& law = coupled.contact;
    if (law.friction_coefficient > 0 && law.friction_heat_fraction > 0 &&
        law.friction_heat_to_tool < 1)
      temperature_range.heated = true;
    solver.set_temperature_range(temperature_range);
    solver.keep_state();  // the last good state for the heat budget's guard
    const CutGauge gauge(definition, initial);
    const double speed = std::hypot(definition.velocity[0], definition.velocity[1]);
    const double cutting_direction[2] = {speed > 0 ? definition.velocity[0] / speed : 1.0,
                                         speed > 0 ? definition.velocity[1] / speed : 0.0};
    const Energies workpiece_initial = solver.energies();
    books.initial_mechanical = workpiece_initial.kinetic + workpiece_initial.elastic;
    const bool budget_on = budget_applies(config);
    if (!budget_on)
      spdlog::warn(
          "the heat budget is not checked in this run: a [[sph.boundary]] prescribes a nonzero "
          "velocity, whose work no energy book holds (docs/stability.md)");
    std::vector<double> tool_temperature(definition.node_count(), definition.initial_temperature);
    const double end_time = double(coupled.windows) * coupled.window_length;
    Cadence frames(config.output.frame_interval, config.output.frame_interval);
    Cadence probes(config.output.interval > 0 ? config.output.interval : end_time / 200,
                   config.output.interval > 0 ? config.output.interval : end_time / 200);
    particles.write_probes(0, initial);
    particles.write_frame(0, initial);
    auto last_progress = WallClock::now();

    auto advance_window = [&](std::int64_t k) {
      const auto start = WallClock::now();
      const double end = double(k + 1) * coupled.window_length;
      const bool frame_at_end = frames.due(end) || k + 1 == coupled.windows;
      // The window's steps: the fixed step, or, where a particle has outrun what it allows, as
      // many equal smaller steps as the stable step asks (Solver::advance_to lands on the end).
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
      contact_list = {listed.builds(), listed.mean_size(), listed.largest_size()};
      const std::int64_t taken = solver.step_count() - steps_before;
      if (taken > coupled.window_steps) {
        if (windows_with_smaller_steps++ == 0)
          spdlog::warn(
              "window {}: {} steps instead of {}: the fastest particle moves at {}, faster than "
              "the fixed SPH step of {} allows (its stable step is {}); such windows are counted "
              "in summary.json",
              k, taken, coupled.window_steps, with_unit(solver.last_max_speed(), "m/s"),
              with_unit(fixed_dt, "s"), with_unit(solver.dt(), "s"));
      }
      solver_seconds += seconds_since(start);
      const double tolerance = 1e-9 * coupled.window_length;
      if (std::abs(driver.accumulator.accumulated_time() - coupled.window_length) > tolerance)
        throw InternalError("coupled: window " + std::to_string(k) + " accumulated " +
                            with_unit(driver.accumulator.accumulated_time(), "s"));
      const contact::ToolMotion m = driver.motion(end);
      coupling::WorkpieceToTool loads = driver.accumulator.finish_window(
          std::uint64_t(k), double(k) * coupled.window_length, m.position);
      loads.length = coupled.window_length;
      const contact::ContactForces& f = driver.accumulator.window_forces();
      books.tool_work += ((f.normal_x + f.friction_x) * definition.velocity[0] +
                          (f.normal_y + f.friction_y) * definition.velocity[1]) *
                         coupled.window_length;
      books.friction_heat += driver.accumulator.window_friction_heat();
      books.interface.window_sent(k, loads);
      return WindowOut{std::move(loads), f};
    };
    // `out`: the window's message and forces; `temperatures_used`: the tool temperatures it was
    // computed with (for the interface temperatures).
    auto log_window = [&](std::int64_t k, double wait, const WindowOut& out,
                          const std::vector<double>& temperatures_used) {
      // The workpiece's books of the answered windows, before returns, against the tool's.
      take_returned_heat(solver, driver);
      if (coupled.conservative) driver.pending_return = books.interface.defect(driver.returned);
      books.interface.heat_returned = driver.returned;
      const Energies now = solver.energies();
      books.workpiece = {now.kinetic - workpiece_initial.kinetic,
                         now.elastic - workpiece_initial.elastic,
                         now.plastic_work - workpiece_initial.plastic_work,
                         now.thermal - workpiece_initial.thermal};
      books.removed = solver.statistics().removed_energy;
      books.body_force_work = workpiece_initial.body_force_potential - now.body_force_potential -
                              books.removed.body_force_potential;
      const double position_x =
          definition.initial_position[0] + definition.velocity[0] * solver.time();
      const ParticleView<double> p = solver.view();
      const double peak = *std::max_element(tool_temperature.begin(), tool_temperature.end());
      const double lowest = *std::min_element(tool_temperature.begin(), tool_temperature.end());
      record.window(k, solver.time(), gauge.cut_length(position_x), position_x, out.forces,
                    cutting_direction, books, wait,
                    interface_temperatures(definition, out.loads, temperatures_used), peak, lowest,
                    reduce_min(backend, p.temperature, p.count),
                    reduce_max(backend, p.temperature, p.count));
      // The first law (HeatBudget): else the state of the last window that passed is written.
      const HeatBudget budget = heat_budget(books, config.taylor_quinney);
      if (budget_on && budget.exceeded()) {
        state_past_last_good = true;
        const HostParticles host = solver.to_host();
        std::size_t hottest = 0;
        for (std::size_t i = 1; i < host.size(); ++i)
          if (!(host.temperature[i] <= host.temperature[hottest])) hottest = i;
        throw NumericalError(
            "window " + std::to_string(k) + " (t = " + with_unit(solver.time(), "s") +
            "): the heat made " + with_unit(budget.heat_made, "J/m") +
            " exceeds the energy put in, " + with_unit(budget.energy_in, "J/m") +
            " (the tool's work " + with_unit(budget.tool_work, "J/m") + ", the body force's " +
            with_unit(budget.body_force_work, "J/m") +
            ", the kinetic and elastic energy at t = 0 " +
            with_unit(budget.initial_mechanical, "J/m") + "), by more than " +
            with_unit(budget.allowed() - budget.energy_in, "J/m") +
            " (5% of it): a numerical failure (the first law); the hottest particle is id " +
            (host.size()
                 ? std::to_string(host.id[hottest]) + " at (" + with_unit(host.x[hottest], "m") +
                       ", " + with_unit(host.y[hottest], "m") + ") at " +
                       with_unit(host.temperature[hottest], "K")
                 : std::string("none")) +
            "; the state at t = " + with_unit(solver.kept_time(), "s") +
            ", the last that passed, is written as particles_last_good.vtu");
      }
      solver.keep_state();
      windows_done = k + 1;
      const bool last = k + 1 == coupled.windows;
      const bool frame = frames.due(solver.time()) || last, probe = probes.due(solver.time());
      if (frame || probe) {
        const HostParticles host = solver.to_host();
        if (probe || last) particles.write_probes(solver.time(), host);
        if (frame) {
          particles.write_frame(solver.time(), host);
          record.chip(solver.time(), gauge.cut_length(position_x), host,
                      {position_x,
                       definition.initial_position[1] + definition.velocity[1] * solver.time()});
        }
        frames.passed(solver.time());
        probes.passed(solver.time());
      }
      if (seconds_since(last_progress) > 1.0 || last) {
        const double elapsed = seconds_since(wall_start);
        const double done = double(k + 1) / double(coupled.windows);
        const contact::CuttingForces forces = record.last_forces();
        const std::string fields = fmt::format(
            "time_s={:.4e} steps={} steps_per_s={:.0f} eta_s={:.0f} "
            "cut_length_mm={:.4f} Fc_N_per_mm={:.2f} Fp_N_per_mm={:.2f} tool_peak_K={:.1f} "
            "removed={}",
            solver.time(), solver.step_count(), double(solver.step_count()) / elapsed,
            elapsed * (1 - done) / done, 1e3 * gauge.cut_length(position_x), 1e-3 * forces.cutting,
            1e-3 * forces.passive, peak, solver.statistics().removed_particles);
        spdlog::info("progress {}", fields);
        report_progress(fields);  // the launcher's channel (the log may carry partner text)
        record.flush();
        particles.flush();
        last_progress = WallClock::now();
      }
    };
    auto take_result = [&](std::int64_t k, const coupling::ToolToWorkpiece& result) {
      tool_temperature = result.boundary_temperature;
      driver.set_tool_temperature(tool_temperature);
      // The maximum principle from here on: the temperatures that drive the workpiece (its
      // initial and held ones, the tool's initial one and every one it has sent) bound every
      // later temperature (the heat given back is spread within it: ContactDriver). Anchored to the
      // driving temperatures, not to the particles' own: an excursion within one window's slack is
      // not carried into the next.
      if (!tool_temperature.empty()) {
        const auto [coolest, hottest] =
            std::minmax_element(tool_temperature.begin(), tool_temperature.end());
        temperature_range.widen(*coolest, *hottest);
        TemperatureRange range = solver.temperature_range();
        range.lowest = temperature_range.lowest;
        range.highest = temperature_range.highest;
        solver.set_temperature_range(range);
      }
      books.interface.result_taken(k, result);
    };

    // The windows in the scheme's order (coupling/schemes): each window's message and forces,
    // and the tool temperatures it was computed with, kept until its answer is in.
    struct Windows : coupling::WorkpieceWindows {
      std::function<WindowOut(std::int64_t)> advance_window;
      std::function<void(std::int64_t, const coupling::ToolToWorkpiece&)> take;
      std::function<void(std::int64_t, double, const WindowOut&, const std::vector<double>&)> log;
      const std::vector<double>* tool_temperature = nullptr;
      std::map<std::int64_t, std::pair<WindowOut, std::vector<double>>> open;
      coupling::WorkpieceToTool advance(std::int64_t k) override {
        const std::vector<double> used = *tool_temperature;
        WindowOut out = advance_window(k);
        coupling::WorkpieceToTool loads = out.loads;
        open.emplace(k, std::make_pair(std::move(out), used));
        return loads;
      }
      void take_result(std::int64_t k, const coupling::ToolToWorkpiece& result) override {
        take(k, result);
      }
      void complete(std::int64_t k, double wait_s) override {
        const auto window = open.find(k);
        log(k, wait_s, window->second.first, window->second.second);
        open.erase(window);
      }
    } windows;
    windows.advance_window = advance_window;
    windows.take = take_result;
    windows.log = log_window;
    windows.tool_temperature = &tool_temperature;
    exchange_seconds =
        coupling::run_workpiece_windows(coupled.scheme, coupled.windows, windows, tool);
    // The last window's defect: one closing step carries it into the particles (no contact).
    if (coupled.conservative && driver.pending_return != 0) {
      driver.closing = true;
      solver.step();
      driver.closing = false;
      take_returned_heat(solver, driver);
      books.interface.heat_returned = driver.returned;
      books.workpiece.thermal = solver.energies().thermal - workpiece_initial.thermal;
    }
    tool.finish();
    record.flush();
    particles.flush();
    record.write_chip_profile(out_dir);
    record.write_rake_face(out_dir, definition, tool_temperature);
    write_summary("completed");
    const contact::CuttingForces steady = record.steady_forces();
    spdlog::info(
        "sph: {} run ({}) of {} windows x {} steps done in {}, exchange wait {} ({} per "
        "window); forces on the tool over the steady part: Fc {} N/mm, Fp {} N/mm",
        tool.rigid() ? "rigid-tool" : "coupled", coupling::to_string(coupled.scheme),
        coupled.windows, coupled.window_steps, with_unit(seconds_since(wall_start), "s"),
        with_unit(exchange_seconds, "s"),
        with_unit(exchange_seconds / double(coupled.windows), "s"), 1e-3 * steady.cutting,
        1e-3 * steady.passive);
  } catch (const std::exception& failure) {
    // What failed after a stop signal is the stop's consequence: the run ends as stopped.
    const std::optional<StopRequested> stop = stop_behind(failure);
    const std::exception& error = stop ? *stop : failure;
    // The partner first (it stops waiting), then what this side has: the last good state of a
    // numerical failure, the rows kept, summary.json with the reason and the last whole window.
    tool.abort(std::string("sph_solver: ") + error.what());
    const bool numerical = dynamic_cast<const NumericalError*>(&error) != nullptr;
    if (numerical) spdlog::error("{}", error.what());
    io::record_failure(summary, error);
    try {
      if (numerical && state_past_last_good)  // the heat budget: the state is past the last good
        particles.write_last_good(solver.kept_time(), solver.kept_state());
      else if (numerical)
        particles.write_last_good(solver.time(), solver.to_host());
      record.flush();
      particles.flush();
    } catch (const std::exception& also) {
      spdlog::warn("outputs after the failure: {}", also.what());
    }
    try {
      write_summary(summary["status"].get<std::string>());
    } catch (const std::exception& also) {
      spdlog::warn("summary.json after the failure: {}", also.what());
    }
    if (stop) throw *stop;
    throw;
  }
  return 0;
}

}  // namespace cosim::sph::coupled
