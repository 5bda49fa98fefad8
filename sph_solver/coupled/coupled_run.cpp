// The coupled workpiece run's wiring: the solver, the tool (the FEM partner or a rigid tool), the
// contact on it, the windows (run_windows.hpp) in the scheme's order (coupling/schemes), the
// outputs at the end and on every failure (docs/coupling.md has the accounting, docs/cutting.md
// the outputs of a cut).
#include "coupled_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "contact_driver.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"
#include "cosim/coupling/window_scheme.hpp"
#include "cosim/io/output_folder.hpp"
#include "cosim/io/summary_json.hpp"
#include "cosim/sph/particle_outputs.hpp"
#include "cut_record.hpp"
#include "run_windows.hpp"

namespace cosim::sph::coupled {

namespace fs = std::filesystem;

namespace {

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
  ParticleOutputs particles(config, initial, out_dir);
  CutRecord record(out_dir, config.taylor_quinney, cut);
  RunTally tally;
  auto write_summary = [&](const std::string& status) {
    write_run_summary(summary, status, solver, coupled, tally, record, wall_start, out_dir);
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
    RunWindows windows(
        {config, coupled, backend, definition, solver, driver, record, particles, wall_start},
        tally, temperature_range, initial);
    particles.write_probes(0, initial);
    particles.write_frame(0, initial);
    // The windows in the scheme's order (coupling/schemes), then the closing step.
    tally.exchange_seconds =
        coupling::run_workpiece_windows(coupled.scheme, coupled.windows, windows, tool);
    windows.close();
    tool.finish();
    record.flush();
    particles.flush();
    record.write_chip_profile(out_dir);
    record.write_rake_face(out_dir, definition, windows.tool_temperature());
    write_summary("completed");
    const contact::CuttingForces steady = record.steady_forces();
    spdlog::info(
        "sph: {} run ({}) of {} windows x {} steps done in {}, exchange wait {} ({} per "
        "window); forces on the tool over the steady part: Fc {} N/mm, Fp {} N/mm",
        tool.rigid() ? "rigid-tool" : "coupled", coupling::to_string(coupled.scheme),
        coupled.windows, coupled.window_steps, with_unit(seconds_since(wall_start), "s"),
        with_unit(tally.exchange_seconds, "s"),
        with_unit(tally.exchange_seconds / double(coupled.windows), "s"), 1e-3 * steady.cutting,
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
      if (numerical &&
          tally.state_past_last_good)  // the heat budget: the state is past the last good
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
