// The standalone run: prescribed contact data, fixed time steps, outputs at set intervals.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "cosim/core/errors.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"
#include "cosim/fem/run_outputs.hpp"
#include "cosim/fem/runs.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "cosim/io/summary_json.hpp"

namespace cosim::fem {

namespace {
std::size_t steps_in(double interval, double dt, std::size_t fallback) {
  if (interval <= 0) return fallback;
  return std::max<std::size_t>(1, std::size_t(std::llround(interval / dt)));
}
}  // namespace

int run_standalone(const ToolModel& model, const Backend& backend, const std::string& out_dir,
                   std::uint64_t scene_hash) {
  const FemConfig& config = model.config;
  const double dt = config.time.time_step;
  if (!(config.end_time > 0))
    throw InputError(config.where + ": fem.end_time must be given (> 0 s) for a standalone run");
  const std::size_t total = std::size_t(std::llround(config.end_time / dt));
  if (total == 0) throw InputError(config.where + ": fem.end_time is shorter than one time step");
  ThermalSolver solver(backend, model.mesh, model.system, model.interface, config.time,
                       config.initial_temperature);
  const coupling::WorkpieceToTool data = prescribed_interface_data(model);
  solver.set_interface_data(data);  // refuses an explicit dt above the stability bound
  double friction_power = 0;        // [W/m]
  for (std::size_t s = 0; s < data.friction_heat_a.size(); ++s)
    friction_power += data.friction_heat_a[s] + data.friction_heat_b[s];
  const double bound = solver.explicit_stability_bound();
  spdlog::info("{} on {}: dt = {}, {} steps, forward-Euler bound {}", to_string(config.time.scheme),
               backend.description(), with_unit(dt, "s"), count_text(double(total)),
               with_unit(bound, "s"));

  RunOutputs outputs(model, out_dir, solver.internal_energy());
  // A failed run's record: why, how far (io::record_failure), as summary.json.
  auto failed = [&](const std::exception& error) {
    nlohmann::json summary = io::summary_header("fem_solver", config.scene_name, scene_hash);
    summary["mode"] = "standalone";
    io::record_failure(summary, error);
    summary["steps"] = solver.steps_done();
    summary["end_time_s"] = solver.time();
    try {
      outputs.write_summary(summary);
    } catch (const std::exception& also) {
      spdlog::warn("summary.json after the failure: {}", also.what());
    }
  };
  const std::size_t record_every = steps_in(config.output_interval, dt, 1);
  const std::size_t frame_every = steps_in(config.frame_interval, dt, total);
  std::vector<double> temperature = solver.temperature();
  double heat_in = 0, peak = config.initial_temperature, solve_seconds = 0;
  try {
    outputs.record(solver, temperature, 0, 0);
    outputs.frame(solver, temperature);
    for (std::size_t done = 0; done < total;) {
      throw_if_stop_requested(("at step " + std::to_string(done)).c_str());
      const std::size_t next_record = std::min(total, (done / record_every + 1) * record_every);
      const std::size_t next_frame = std::min(total, (done / frame_every + 1) * frame_every);
      const std::size_t until = std::min(next_record, next_frame);
      const auto start = WallClock::now();
      solver.advance(until - done);
      backend.synchronize();
      solve_seconds += seconds_since(start);
      done = until;
      temperature = solver.temperature();
      for (double t : temperature)
        if (!std::isfinite(t))
          throw NumericalError("tool temperature is not finite at t = " +
                               with_unit(solver.time(), "s"));
      heat_in += solver.take_heat_in();
      peak = std::max(peak, *std::max_element(temperature.begin(), temperature.end()));
      if (done == next_record)
        outputs.record(solver, temperature, heat_in, friction_power * solver.time());
      if (done == next_frame) outputs.frame(solver, temperature);
    }
  } catch (const std::exception& error) {
    failed(error);
    throw;
  }
  const double energy_change = solver.internal_energy() - outputs.initial_energy();
  nlohmann::json summary = io::summary_header("fem_solver", config.scene_name, scene_hash);
  summary["mode"] = "standalone";
  summary["status"] = "completed";
  summary["exit_code"] = 0;
  summary.update(solver_settings(config, backend));
  summary["nodes"] = model.mesh.node_count();
  summary["triangles"] = model.mesh.triangle_count();
  summary["nonzeros"] = model.system.pattern.nonzeros();
  summary["steps"] = solver.steps_done();
  summary["time_step_s"] = dt;
  summary["end_time_s"] = solver.time();
  summary["explicit_stability_bound_s"] = bound;
  summary["linear_iterations"] = solver.linear_iterations();
  summary["solve_wall_time_s"] = solve_seconds;
  summary["time_per_step_s"] = solve_seconds / double(total);
  summary["peak_tool_temperature_K"] = peak;
  summary["heat_into_tool_J_per_m"] = heat_in;
  summary["friction_heat_to_tool_J_per_m"] = friction_power * solver.time();
  summary["tool_internal_energy_change_J_per_m"] = energy_change;
  summary["heat_through_other_faces_J_per_m"] =
      outputs.other_faces_carry_heat() ? energy_change - heat_in : 0.0;
  summary["energy_balance_defect_J_per_m"] =
      outputs.other_faces_carry_heat() ? 0.0 : energy_change - heat_in;
  nlohmann::json probes = nlohmann::json::object();
  for (const auto& probe : model.probes) probes[probe.name + "_K"] = probe.value(temperature);
  summary["final_probe_temperatures"] = probes;
  outputs.write_summary(summary);
  spdlog::info("done: {} steps, {} per step, peak {}, heat in {}", count_text(double(total)),
               with_unit(solve_seconds / double(total), "s"), with_unit(peak, "K"),
               with_unit(heat_in, "J/m"));
  return 0;
}

}  // namespace cosim::fem
