// The coupled workpiece run: SPH windows between exchanges with the tool partner, in the serial
// explicit, parallel explicit (one window of lag) or sub-cycling scheme, with both sides' energy
// books logged every window (docs/coupling.md has the accounting).
#include "coupled_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "contact_loads.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/interface_accumulator.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/coupling/session.hpp"
#include "cosim/io/csv_writer.hpp"
#include "cosim/io/summary_json.hpp"
#include "cosim/sph/particles.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph::coupled {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The workpiece side's state of the contact between exchanges, driven from the solver's loop
// contact or its hook ([coupling] contact_pass): the contact step through SolverContact (loads
// added to the solver's arrays, the friction history in the solver's own partner arrays), the
// window's interface data, and the return of the energy defect.
struct ContactDriver {
  const Backend& backend;
  contact::SolverContact<double> contact;
  contact::InterfaceAccumulator accumulator;
  coupling::InterfaceDefinition definition;
  DeviceArray<double> tool_temperature;  // per boundary node [K], as last received
  DeviceArray<double> weight;            // per particle, for spreading the returned heat
  // Heat [J/m] the tool did not book of what the particles gave (the scheme's defect), to be
  // given back to the particles in contact at the next step; and what was given back so far.
  double pending_return = 0, returned = 0;
  bool closing = false;  // the last step: only the pending heat, no contact

  ContactDriver(const Backend& b, const contact::ContactModel& m,
                const coupling::InterfaceDefinition& d, std::size_t particles)
      : backend(b),
        contact(m, particles),
        accumulator(b, d.segment_count()),
        definition(d),
        tool_temperature(b, d.node_count()),
        weight(b, particles) {
    set_tool_temperature(std::vector<double>(d.node_count(), d.initial_temperature));
  }

  void set_tool_temperature(const std::vector<double>& t) { tool_temperature.copy_from_host(t); }

  contact::ToolMotion motion(double time) const {
    contact::ToolMotion m;
    for (int k = 0; k < 2; ++k) {
      m.position[k] = definition.initial_position[k] + definition.velocity[k] * time;
      m.velocity[k] = definition.velocity[k];
    }
    return m;
  }

  // The contact runs in the solver's loops (Solver::set_loop_contact, inside the position loop
  // or beside the force loop): plan before it, finish once it is done. The solver's loads are
  // zero before, so at finish they hold exactly the contact's forces and heat rates (on the
  // listed particles only, which is all after_contact changes: its weights are |heat|).
  // history_x, history_y: the friction history in the solver's current order (its partner
  // arrays, which it reorders with the particles and restores on a failure replay). bound: the
  // solver's (contact::sph_motion_bound), so the contact steps over its near list.
  contact::LoopContact plan(const ParticleView<double>& p, const ExternalLoads<double>& loads,
                            double time, double dt, double* history_x, double* history_y,
                            const contact::ParticleMotionBound& bound) {
    const contact::SolverParticles<double> particles = particles_of(p, history_x, history_y, bound);
    step_accumulator = closing ? nullptr : &accumulator;
    step_loads = loads;
    step_count = p.count;
    step_dt = dt;
    contact::LoopContact planned = contact.plan_loop_step(
        particles, contact::SolverLoads<double>{loads.force_x, loads.force_y, loads.heat},
        motion(time), dt, tool_temperature.data(), step_accumulator);
    // after_contact changes the loads only on a closing step or with heat to give back (once a
    // window in a conservative run): on every other step they are final at the contact.
    planned.loads_final = !closing && pending_return == 0;
    return planned;
  }

  void finish() {
    contact.finish_loop_step(step_accumulator);
    after_contact(step_loads, step_count, step_dt);
  }

  // The same step as one call of the solver's external-load hook, after its position loop
  // ([coupling] contact_pass = "after_position_loop").
  void hook_step(const ParticleView<double>& p, const ExternalLoads<double>& loads, double time,
                 double dt, double* history_x, double* history_y,
                 const contact::ParticleMotionBound& bound) {
    const contact::SolverParticles<double> particles = particles_of(p, history_x, history_y, bound);
    contact.step(particles, contact::SolverLoads<double>{loads.force_x, loads.force_y, loads.heat},
                 motion(time), dt, tool_temperature.data(), closing ? nullptr : &accumulator);
    after_contact(loads, p.count, dt);
  }

 private:
  static contact::SolverParticles<double> particles_of(const ParticleView<double>& p,
                                                       double* history_x, double* history_y,
                                                       const contact::ParticleMotionBound& bound) {
    contact::SolverParticles<double> particles =
        contact::solver_particles_of<double>(p, fixed_temperature_flag);
    particles.friction_history_x = history_x;
    particles.friction_history_y = history_y;
    particles.motion_bound = bound;
    return particles;
  }

  // After the contact of a step: a closing step's forces dropped, the pending heat spread.
  void after_contact(const ExternalLoads<double>& loads, std::size_t count, double dt) {
    if (closing) {
      // Forces of a step that is not part of any window: none.
      fill_zero(backend, count, loads.force_x);
      fill_zero(backend, count, loads.force_y);
    }
    if (pending_return != 0 || closing) {
      const double sum = contact_weights(backend, count, loads.heat, weight.data());
      if (sum > 0) {
        add_spread_heat(backend, count, loads.heat, weight.data(), sum, pending_return / dt,
                        !closing);
        returned += pending_return;
        pending_return = 0;
      } else if (closing) {
        fill_zero(backend, count, loads.heat);  // nobody in contact: the defect stays booked
      }
    }
  }

  // The planned step's, for finish().
  contact::InterfaceAccumulator* step_accumulator = nullptr;
  ExternalLoads<double> step_loads;
  std::size_t step_count = 0;
  double step_dt = 0;
};

double mean_contact_temperature(const coupling::InterfaceDefinition& d,
                                const std::vector<double>& temperature) {
  std::vector<char> on(d.node_count(), 0);
  for (std::size_t s = 0; s < d.segment_count(); ++s)
    if (d.segment_may_contact[s]) on[d.segment_nodes[2 * s]] = on[d.segment_nodes[2 * s + 1]] = 1;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < on.size(); ++i)
    if (on[i]) sum += temperature[i], ++n;
  return n ? sum / double(n) : 0.0;
}

}  // namespace

int run_workpiece_partner(const Config& config, const CoupledConfig& coupled,
                          const Backend& backend, const std::string& out_dir,
                          std::uint64_t scene_hash) {
  if (config.precision != "double")
    throw InputError("sph.precision = \"" + config.precision +
                     "\": the coupled mode runs in double (the contact library's arrays)");
  const auto wall_start = Clock::now();
  fs::create_directories(out_dir);
  Solver<double> solver(config, backend);
  if (std::abs(solver.dt() - config.numerics.max_dt) > 1e-12 * config.numerics.max_dt)
    throw InputError(
        "sph.time.max_dt = " + std::to_string(config.numerics.max_dt) +
        " s is above the solver's stability bound (dt = " + std::to_string(solver.dt()) +
        " s): a coupled window needs a fixed step, lower max_dt");

  coupling::SolverIdentity self;
  self.solver_name = "sph_solver";
  self.solver_version = "0.1.0";
  self.role = coupling::SolverRole::workpiece;
  self.scene_hash = scene_hash;
  self.capabilities = {to_string(coupled.scheme), backend.is_cuda() ? "cuda" : "cpu"};
  coupling::WorkpieceSession session(coupled.channel, self);

  nlohmann::json summary = io::summary_header("sph_solver", config.name, scene_hash);
  try {
    const coupling::SolverIdentity partner = session.handshake();
    spdlog::info("partner {} {} (protocol {}.{}) on {}", partner.solver_name,
                 partner.solver_version, partner.major, partner.minor, coupled.channel.endpoint);
    const coupling::InterfaceDefinition definition = session.receive_interface();
    const contact::ContactModel model(backend, definition, coupled.contact);
    ContactDriver driver(backend, model, definition, solver.particle_count());
    const std::size_t history_x = solver.add_particle_array();
    const std::size_t history_y = solver.add_particle_array();
    using Pass = CoupledConfig::ContactPass;
    const Pass contact_pass = contact_pass_for(coupled, solver.particle_count());
    if (coupled.contact_pass == Pass::automatic)
      spdlog::info("contact pass: {} ([coupling] contact_pass = \"auto\": {} particles, {} {})",
                   to_string(contact_pass), solver.particle_count(),
                   contact_pass == Pass::beside_velocity_loop ? ">=" : "<",
                   coupled.contact_pass_auto_particles);
    else
      spdlog::info("contact pass: {} ([coupling] contact_pass)", to_string(contact_pass));
    if (contact_pass != Pass::after_position_loop) {
      Solver<double>::LoopContactHook in_loop;
      in_loop.placement = contact_pass == Pass::beside_velocity_loop
                              ? Solver<double>::LoopContactPlacement::beside_velocity_loop
                              : Solver<double>::LoopContactPlacement::in_position_loop;
      in_loop.plan = [&driver, &solver, history_x, history_y](const ParticleView<double>& p,
                                                              const ExternalLoads<double>& l,
                                                              double t, double dt) {
        return driver.plan(p, l, t, dt, solver.particle_array(history_x),
                           solver.particle_array(history_y), contact::sph_motion_bound(solver));
      };
      in_loop.finish = [&driver] { driver.finish(); };
      solver.set_loop_contact(std::move(in_loop));
    } else {
      solver.set_external_load_hook(
          [&driver, &solver, history_x, history_y](
              const ParticleView<double>& p, const ExternalLoads<double>& l, double t, double dt) {
            driver.hook_step(p, l, t, dt, solver.particle_array(history_x),
                             solver.particle_array(history_y), contact::sph_motion_bound(solver));
          });
    }

    io::CsvWriter energy((fs::path(out_dir) / "energy.csv").string(),
                         {{"time", "s"},
                          {"heat_out_of_workpiece", "J/m"},
                          {"friction_heat_to_tool", "J/m"},
                          {"heat_into_tool", "J/m"},
                          {"heat_returned_to_workpiece", "J/m"},
                          {"workpiece_thermal_energy", "J/m"},
                          {"tool_internal_energy", "J/m"},
                          {"total_energy", "J/m"},
                          {"book_difference", "J/m"}});
    io::CsvWriter windows_csv((fs::path(out_dir) / "windows.csv").string(),
                              {{"window", "1"},
                               {"time", "s"},
                               {"exchange_wait", "s"},
                               {"interface_temperature_mean", "K"},
                               {"interface_temperature_max", "K"},
                               {"tool_boundary_temperature_min", "K"},
                               {"workpiece_temperature_min", "K"},
                               {"workpiece_temperature_max", "K"}});
    // The specific forces [N/m] on the tool, the window's average: along the tool's motion
    // relative to the workpiece (+x for a tool at rest), Fc the resistance, Fp the push +90
    // degrees from it (docs/contact.md).
    io::CsvWriter forces_csv((fs::path(out_dir) / "forces.csv").string(),
                             {{"window", "1"},
                              {"time", "s"},
                              {"force_on_tool_x", "N/m"},
                              {"force_on_tool_y", "N/m"},
                              {"cutting_force", "N/m"},
                              {"passive_force", "N/m"}});
    const double speed = std::hypot(definition.velocity[0], definition.velocity[1]);
    const double cutting_direction[2] = {speed > 0 ? definition.velocity[0] / speed : 1.0,
                                         speed > 0 ? definition.velocity[1] / speed : 0.0};
    contact::CuttingForces last_forces;
    const double workpiece_initial = solver.energies().thermal;
    double heat_out = 0, friction_to_tool = 0, heat_in = 0, tool_energy = 0, tool_initial = 0;
    // The workpiece's books of the windows whose results are in (parallel: one window behind).
    double given_answered = 0;
    std::vector<double> given_by_window;
    bool have_tool_energy = false;
    double exchange_seconds = 0, solver_seconds = 0;
    std::vector<double> tool_temperature(definition.node_count(), definition.initial_temperature);
    auto last_progress = Clock::now();

    auto advance_window = [&](std::int64_t k) {
      const auto start = Clock::now();
      const double end = double(k + 1) * coupled.window_length;
      for (std::int64_t step = 0; step < coupled.window_steps; ++step) solver.step();
      solver_seconds += seconds_since(start);
      const double tolerance = 1e-9 * coupled.window_length;
      if (std::abs(driver.accumulator.accumulated_time() - coupled.window_length) > tolerance)
        throw InternalError("coupled: window " + std::to_string(k) + " accumulated " +
                            std::to_string(driver.accumulator.accumulated_time()) + " s");
      const contact::ToolMotion m = driver.motion(end);
      coupling::WorkpieceToTool loads = driver.accumulator.finish_window(
          std::uint64_t(k), double(k) * coupled.window_length, m.position);
      loads.length = coupled.window_length;
      const contact::ContactForces& f = driver.accumulator.window_forces();
      last_forces = contact::cutting_forces(f, cutting_direction);
      forces_csv.write_row({double(k), end, -(f.normal_x + f.friction_x),
                            -(f.normal_y + f.friction_y), last_forces.cutting,
                            last_forces.passive});
      heat_out += loads.heat_out_of_workpiece;
      friction_to_tool += loads.friction_heat_to_tool;
      given_by_window.push_back(loads.heat_out_of_workpiece + loads.friction_heat_to_tool);
      return loads;
    };
    auto take_result = [&](std::int64_t k, const coupling::ToolToWorkpiece& result) {
      tool_temperature = result.boundary_temperature;
      driver.set_tool_temperature(tool_temperature);
      if (!have_tool_energy) {
        tool_initial = result.tool_internal_energy - result.heat_into_tool;
        have_tool_energy = true;
      }
      heat_in += result.heat_into_tool;
      given_answered += given_by_window.at(std::size_t(k));
      tool_energy = result.tool_internal_energy;
      // What the particles gave in the window and the tool did not book (or booked beyond it):
      // given back to the particles in contact, so that the particle loses what the tool gains.
    };
    auto write_energy_row = [&] {
      const double wp = solver.energies().thermal - workpiece_initial;
      const double tool = have_tool_energy ? tool_energy - tool_initial : 0.0;
      energy.write_row({solver.time(), heat_out, friction_to_tool, heat_in, driver.returned, wp,
                        tool, wp + tool, given_answered - driver.returned - heat_in});
    };
    auto log_window = [&](std::int64_t k, double wait) {
      // The workpiece's books of the answered windows, before returns, against the tool's.
      if (coupled.conservative) driver.pending_return = given_answered - driver.returned - heat_in;
      write_energy_row();
      const double peak = *std::max_element(tool_temperature.begin(), tool_temperature.end());
      const double mean = mean_contact_temperature(definition, tool_temperature);
      const double lowest = *std::min_element(tool_temperature.begin(), tool_temperature.end());
      const ParticleView<double> p = solver.view();
      windows_csv.write_row({double(k), solver.time(), wait, mean, peak, lowest,
                             reduce_min(backend, p.temperature, p.count),
                             reduce_max(backend, p.temperature, p.count)});
      if (seconds_since(last_progress) > 1.0 || k + 1 == coupled.windows) {
        const double elapsed = seconds_since(wall_start);
        const double done = double(k + 1) / double(coupled.windows);
        spdlog::info(
            "progress time_s={:.4e} steps={} steps_per_s={:.0f} eta_s={:.0f} "
            "interface_T_K={:.3f} tool_max_K={:.3f}",
            solver.time(), solver.step_count(), double(solver.step_count()) / elapsed,
            elapsed * (1 - done) / done, mean, peak);
        energy.flush();
        windows_csv.flush();
        forces_csv.flush();
        last_progress = Clock::now();
      }
    };

    const bool parallel = coupled.scheme == Scheme::parallel_explicit;
    std::optional<coupling::WorkpieceToTool> in_flight;
    for (std::int64_t k = 0; k < coupled.windows; ++k) {
      coupling::WorkpieceToTool loads = advance_window(k);
      double wait = 0;
      if (parallel) {
        // Window k was computed with the tool temperatures of window k - 2 while the tool worked
        // on window k - 1: collect that result now, then hand window k over.
        if (in_flight) {
          const auto start = Clock::now();
          const coupling::ToolToWorkpiece result = session.receive_window_result();
          wait = seconds_since(start);
          take_result(k - 1, result);
        }
        const auto start = Clock::now();
        session.send_window(loads);
        wait += seconds_since(start);
        in_flight = std::move(loads);
        if (k > 0) log_window(k - 1, wait);
      } else {
        const auto start = Clock::now();
        session.send_window(loads);
        const coupling::ToolToWorkpiece result = session.receive_window_result();
        wait = seconds_since(start);
        take_result(k, result);
        log_window(k, wait);
      }
      exchange_seconds += wait;
    }
    if (parallel && in_flight) {
      const auto start = Clock::now();
      take_result(coupled.windows - 1, session.receive_window_result());
      const double wait = seconds_since(start);
      exchange_seconds += wait;
      log_window(coupled.windows - 1, wait);
    }
    // The last window's defect: one closing step carries it into the particles (no contact).
    if (coupled.conservative && driver.pending_return != 0) {
      driver.closing = true;
      solver.step();
      driver.closing = false;
      write_energy_row();
    }
    session.finish();
    energy.flush();
    windows_csv.flush();
    forces_csv.flush();

    const double wp_change = solver.energies().thermal - workpiece_initial;
    const double tool_change = tool_energy - tool_initial;
    const double wall = seconds_since(wall_start);
    summary["status"] = "completed";
    summary["mode"] = "workpiece_partner";
    summary["endpoint"] = coupled.channel.endpoint;
    summary["partner"] = partner.solver_name;
    summary["scheme"] = to_string(coupled.scheme);
    summary["backend"] = backend.description();
    summary["device"] = backend.device_name();
    summary["placement"] = io::placement_record(backend);
    summary["particles"] = solver.particle_count();
    summary["steps"] = solver.step_count();
    summary["windows"] = coupled.windows;
    summary["window_steps"] = coupled.window_steps;
    summary["window_length_s"] = coupled.window_length;
    summary["end_time_s"] = solver.time();
    summary["wall_time_s"] = wall;
    summary["solver_time_s"] = solver_seconds;
    summary["exchange_wait_s"] = exchange_seconds;
    summary["exchange_wait_per_window_s"] = exchange_seconds / double(coupled.windows);
    summary["time_per_step_s"] =
        solver_seconds / double(std::max<std::int64_t>(1, solver.step_count()));
    summary["interface_temperature_mean_K"] =
        mean_contact_temperature(definition, tool_temperature);
    summary["last_window_cutting_force_N_per_m"] = last_forces.cutting;
    summary["last_window_passive_force_N_per_m"] = last_forces.passive;
    summary["energy"] = {
        {"heat_out_of_workpiece_J_per_m", heat_out},
        {"friction_heat_to_tool_J_per_m", friction_to_tool},
        {"heat_into_tool_J_per_m", heat_in},
        {"heat_returned_to_workpiece_J_per_m", driver.returned},
        {"book_difference_J_per_m", heat_out + friction_to_tool - driver.returned - heat_in},
        {"workpiece_thermal_change_J_per_m", wp_change},
        {"tool_internal_change_J_per_m", tool_change},
        {"total_change_J_per_m", wp_change + tool_change},
        {"conservative", coupled.conservative}};
    io::write_json_file((fs::path(out_dir) / "summary.json").string(), summary);
    spdlog::info(
        "sph: coupled run ({}) of {} windows x {} steps done in {:.2f} s, exchange wait "
        "{:.3f} s ({:.1f} us per window)",
        to_string(coupled.scheme), coupled.windows, coupled.window_steps, wall, exchange_seconds,
        1e6 * exchange_seconds / double(coupled.windows));
  } catch (const std::exception& error) {
    session.abort(std::string("sph_solver: ") + error.what());
    throw;
  }
  return 0;
}

}  // namespace cosim::sph::coupled
