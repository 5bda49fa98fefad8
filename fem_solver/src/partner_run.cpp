// fem_solver as the tool partner of the coupling protocol: one solve per window.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>

#include "cosim/core/errors.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"
#include "cosim/coupling/protocol_errors.hpp"
#include "cosim/coupling/session.hpp"
#include "cosim/coupling/window_scheme.hpp"
#include "cosim/fem/run_outputs.hpp"
#include "cosim/fem/runs.hpp"
#include "cosim/fem/temperature_bounds.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "cosim/io/summary_json.hpp"

namespace cosim::fem {

namespace {

// The whole number of time steps in a window, at most max_steps; PartnerError when the window is
// not one, or asks for more (a window that does not fit the scene).
std::size_t steps_in_window(const coupling::WorkpieceToTool& window, double dt,
                            std::int64_t max_steps) {
  const double ratio = window.length / dt;
  const std::string which = "window " + std::to_string(window.window_index) + " has length " +
                            with_unit(window.length, "s");
  if (!(window.length > 0) || !(ratio <= double(max_steps) * (1 + 1e-9)))
    throw PartnerError(
        which + ": " + count_text(ratio) + " steps of fem.time_step = " + with_unit(dt, "s") +
        ", outside 1 .. fem.max_steps_per_window = " + count_text(double(max_steps)) +
        " (the window does not fit this scene)");
  const std::int64_t steps = whole_count(ratio);
  if (steps == 0)
    throw PartnerError(which + ", not a whole number of the tool's time steps fem.time_step = " +
                       with_unit(dt, "s"));
  return std::size_t(steps);
}

// The window against the scene both sides read (FemConfig::scene_windows): its length is the
// scene's, its start index x length, its index below the scene's count; else a protocol error
// naming the field, the value received and the scene's.
void check_scene_window(const coupling::WorkpieceToTool& window,
                        const FemConfig::SceneWindows& scene) {
  // Ten digits where the values are close (else both would print alike), else four.
  auto digits = [](double a, double b) { return std::abs(a - b) < 1e-3 * std::abs(b) ? 10 : 4; };
  const std::string rule =
      "coupling.window_steps x sph.time.max_dt = " + std::to_string(scene.steps) + " x " +
      with_unit(scene.length / double(scene.steps), "s");
  if (!(window.window_index < std::uint64_t(scene.count)))
    throw coupling::ProtocolError("window.window_index",
                                  "below the scene's window count " + std::to_string(scene.count) +
                                      " (sph.time.end / window length " +
                                      with_unit(scene.length, "s") + ")",
                                  std::to_string(window.window_index));
  if (!(std::abs(window.length - scene.length) <= 1e-9 * scene.length))
    throw coupling::ProtocolError(
        "window.length", "the scene's window " + with_unit(scene.length, "s") + " (" + rule + ")",
        with_unit(window.length, "s", digits(window.length, scene.length)),
        "window " + std::to_string(window.window_index));
  const double start = double(window.window_index) * scene.length;
  if (!(std::abs(window.start_time - start) <= 1e-9 * (start + scene.length)))
    throw coupling::ProtocolError(
        "window.start_time",
        "window_index x the scene's window length = " +
            with_unit(start, "s", digits(start + scene.length, window.start_time)),
        with_unit(window.start_time, "s", digits(window.start_time, start + scene.length)),
        "window " + std::to_string(window.window_index));
}

double friction_power(const coupling::WorkpieceToTool& window) {
  double power = 0;
  for (std::size_t s = 0; s < window.friction_heat_a.size(); ++s)
    power += window.friction_heat_a[s] + window.friction_heat_b[s];
  return power;
}

}  // namespace

int run_tool_partner(const ToolModel& model, const Backend& backend,
                     const coupling::ChannelOptions& channel, const std::string& out_dir,
                     std::uint64_t scene_hash) {
  const FemConfig& config = model.config;
  const double dt = config.time.time_step;
  ThermalSolver solver(backend, model.mesh, model.system, model.interface, config.time,
                       config.initial_temperature);
  RunOutputs outputs(model, out_dir, solver.internal_energy());

  coupling::SolverIdentity self;
  self.solver_name = "fem_solver";
  self.solver_version = "0.1.0";
  self.role = coupling::SolverRole::tool;
  self.scene_hash = scene_hash;
  self.capabilities = {"serial-explicit", to_string(config.time.scheme),
                       backend.is_cuda() ? "cuda" : "cpu"};
  coupling::ToolSession session(channel, self);
  std::uint64_t windows = 0;
  double heat_in = 0, friction_in = 0, claimed_out_of_workpiece = 0, solve_seconds = 0, peak = 0;
  nlohmann::json summary = io::summary_header("fem_solver", config.scene_name, scene_hash);
  // The run's record, on every way out: status "completed", or the failure's (io::record_failure
  // has set status, exit code and reason).
  auto write_summary = [&](const std::string& status) {
    summary["status"] = status;
    if (status == "completed") summary["exit_code"] = 0;
    summary["mode"] = "tool_partner";
    summary["endpoint"] = channel.endpoint;
    summary.update(solver_settings(config, backend));
    summary["nodes"] = model.mesh.node_count();
    summary["triangles"] = model.mesh.triangle_count();
    summary["interface_segments"] = model.interface.segment_count();
    summary["windows"] = windows;
    summary["steps"] = solver.steps_done();
    summary["time_step_s"] = dt;
    summary["end_time_s"] = solver.time();
    summary["linear_iterations"] = solver.linear_iterations();
    summary["solve_wall_time_s"] = solve_seconds;
    summary["time_per_step_s"] =
        solver.steps_done() ? solve_seconds / double(solver.steps_done()) : 0.0;
    summary["peak_tool_temperature_K"] = peak;
    summary["heat_into_tool_J_per_m"] = heat_in;
    summary["friction_heat_to_tool_J_per_m"] = friction_in;
    summary["heat_out_of_workpiece_claimed_by_partner_J_per_m"] = claimed_out_of_workpiece;
    const double stored = solver.internal_energy() - outputs.initial_energy();
    summary["tool_internal_energy_change_J_per_m"] = stored;
    summary["energy_balance_defect_J_per_m"] =
        outputs.other_faces_carry_heat() ? 0.0 : stored - heat_in;
    summary["windows_completed"] = windows;
    summary["last_complete_window"] =
        windows > 0 ? nlohmann::json(windows - 1) : nlohmann::json(nullptr);
    outputs.write_summary(summary);
  };
  try {
    const coupling::SolverIdentity partner = session.handshake();
    spdlog::info("partner {} {} (protocol {}.{}) on {}", partner.solver_name,
                 partner.solver_version, partner.major, partner.minor, channel.endpoint);
    session.send_interface(model.interface.definition);
    std::vector<double> temperature = solver.temperature();
    outputs.record(solver, temperature, 0, 0);
    outputs.frame(solver, temperature);
    const std::size_t frame_every =
        config.frame_interval > 0
            ? std::max<std::size_t>(1, std::size_t(std::llround(config.frame_interval / dt)))
            : 0;
    std::uint64_t next_frame_step = frame_every;
    // The window scheme's tool side (coupling/schemes): each window solved and answered in
    // order, checkpoints written as frames.
    struct Session : coupling::WorkpieceLink {
      coupling::ToolSession& session;
      std::uint64_t& answered;  // the windows answered, for the summary of a failed run too
      Session(coupling::ToolSession& s, std::uint64_t& count) : session(s), answered(count) {}
      coupling::ToolEvent receive() override { return session.receive_window(); }
      void send_window_result(const coupling::ToolToWorkpiece& result) override {
        session.send_window_result(result);
        ++answered;
      }
      void confirm_checkpoint() override { session.confirm_checkpoint(); }
    } link(session, windows);
    struct Tool : coupling::ToolWindows {
      std::function<coupling::ToolToWorkpiece(const coupling::WorkpieceToTool&)> solve;
      std::function<void()> write_frame;
      coupling::ToolToWorkpiece answer(const coupling::WorkpieceToTool& window) override {
        return solve(window);
      }
      void checkpoint() override { write_frame(); }  // no restart files yet: the state as a frame
    } tool;
    tool.write_frame = [&] { outputs.frame(solver, solver.temperature()); };
    // The maximum principle, checked after every window (temperature_bounds.hpp).
    TemperatureBounds bounds(config.initial_temperature,
                             config.dirichlet_groups.empty()
                                 ? std::nullopt
                                 : std::optional<double>(config.dirichlet_temperature));
    tool.solve = [&](const coupling::WorkpieceToTool& window) {
      if (config.scene_windows) check_scene_window(window, *config.scene_windows);
      const std::size_t steps = steps_in_window(window, dt, config.max_steps_per_window);
      bounds.add_window(window);
      const std::size_t substeps_before = solver.explicit_substeps();
      solver.set_interface_data(window);
      if (solver.explicit_substeps() != substeps_before)
        spdlog::warn(
            "window {}: forward Euler takes {} sub-steps a step (this window's contact "
            "terms put its stability bound at {}, fem.time_step = {})",
            window.window_index, solver.explicit_substeps(),
            with_unit(solver.explicit_stability_bound(), "s"), with_unit(dt, "s"));
      const auto start = WallClock::now();
      solver.advance(steps);
      backend.synchronize();
      solve_seconds += seconds_since(start);
      coupling::ToolToWorkpiece result;
      result.boundary_temperature = solver.boundary_temperature();
      for (double t : result.boundary_temperature)
        if (!std::isfinite(t))
          throw NumericalError("tool temperature not finite after window " +
                               std::to_string(window.window_index));
      result.heat_into_tool = solver.take_heat_in();
      result.tool_internal_energy = solver.internal_energy();
      heat_in += result.heat_into_tool;
      friction_in += window.length * friction_power(window);
      claimed_out_of_workpiece += window.heat_out_of_workpiece;
      std::vector<double> after = solver.temperature();
      try {
        bounds.check(window.window_index, after);
      } catch (const NumericalError&) {
        outputs.last_good_frame(temperature);  // the state before this window
        throw;
      }
      temperature = std::move(after);
      peak = std::max(peak, *std::max_element(temperature.begin(), temperature.end()));
      outputs.record(solver, temperature, heat_in, friction_in);
      if (frame_every > 0 && solver.steps_done() >= next_frame_step) {
        outputs.frame(solver, temperature);
        next_frame_step += frame_every;
      }
      return result;
    };
    coupling::run_tool_windows(link, tool);
  } catch (const std::exception& error) {
    // The partner first (it stops waiting), then the record of why and how far.
    auto fail = [&](const std::exception& cause) {
      session.abort(std::string("fem_solver: ") + cause.what());
      io::record_failure(summary, cause);
      try {
        write_summary(summary["status"].get<std::string>());
      } catch (const std::exception& also) {
        spdlog::warn("summary.json after the failure: {}", also.what());
      }
    };
    if (const auto stop = stop_behind(error)) {
      fail(*stop);
      throw *stop;
    }
    fail(error);
    throw;
  }
  write_summary("completed");
  spdlog::info("finished after {} windows ({} steps), heat into the tool {}", windows,
               solver.steps_done(), with_unit(heat_in, "J/m"));
  return 0;
}

}  // namespace cosim::fem
