// The standalone run loop and its output files (through cosim_io): probes and energies every
// output interval, VTU frames every frame interval, summary.json at the end or on failure.
#include "cosim/sph/run.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include "cosim/core/errors.hpp"
#include "cosim/core/progress_channel.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"
#include "cosim/io/csv_writer.hpp"
#include "cosim/io/output_folder.hpp"
#include "cosim/io/summary_json.hpp"
#include "cosim/sph/particle_outputs.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph {

namespace {

template <class Real>
int run(const Config& config, const Backend& backend, const std::string& out_dir,
        std::uint64_t scene_hash) {
  namespace fs = std::filesystem;
  io::make_output_folder(out_dir);
  const auto wall_start = WallClock::now();
  Solver<Real> solver(config, backend);

  ParticleOutputs particles(config, solver.to_host(), out_dir);
  io::CsvWriter energy((fs::path(out_dir) / "energy.csv").string(),
                       {{"time", "s"},
                        {"kinetic", "J/m"},
                        {"elastic", "J/m"},
                        {"plastic_work", "J/m"},
                        {"thermal", "J/m"},
                        {"kinetic_plus_elastic_plus_thermal", "J/m"}});
  auto record = [&](bool with_frame) {
    const HostParticles p = solver.to_host();
    particles.write_probes(solver.time(), p);
    const Energies e = solver.energies();
    energy.write_row({solver.time(), e.kinetic, e.elastic, e.plastic_work, e.thermal,
                      e.kinetic + e.elastic + e.thermal});
    particles.flush();
    energy.flush();
    if (with_frame) particles.write_frame(solver.time(), p);
  };

  const double end = config.end_time;
  const double row_interval = config.output.interval > 0 ? config.output.interval : end / 100;
  const double frame_interval =
      config.output.frame_interval > 0 ? config.output.frame_interval : end;
  double next_row = row_interval, next_frame = frame_interval;
  double solver_seconds = 0;
  auto last_progress = WallClock::now();
  nlohmann::json summary = io::summary_header("sph_solver", config.name, scene_hash);
  auto finish = [&](const std::string& status) {
    const double wall = seconds_since(wall_start);
    const SolverStatistics& st = solver.statistics();
    const Energies e = solver.energies();
    summary["status"] = status;
    summary["backend"] = backend.description();
    summary["device"] = backend.device_name();
    summary["placement"] = io::placement_record(backend);
    summary["precision"] = config.precision;
    summary["particles"] = solver.particle_count();
    summary["removed_particles"] = st.removed_particles;
    summary["steps"] = solver.step_count();
    summary["end_time_s"] = solver.time();
    summary["last_dt_s"] = solver.dt();
    summary["wall_time_s"] = wall;
    summary["solver_time_s"] = solver_seconds;
    summary["time_per_step_s"] =
        solver.step_count() ? solver_seconds / double(solver.step_count()) : 0.0;
    summary["neighbour_builds"] = st.neighbour_builds;
    summary["neighbour_search_share"] =
        solver_seconds > 0 ? st.neighbour_seconds / solver_seconds : 0.0;
    summary["energy"] = {{"kinetic_J_per_m", e.kinetic},
                         {"elastic_J_per_m", e.elastic},
                         {"plastic_work_J_per_m", e.plastic_work},
                         {"thermal_J_per_m", e.thermal}};
    io::write_json_file((fs::path(out_dir) / "summary.json").string(), summary);
  };
  try {
    record(true);
    while (solver.time() < end * (1 - 1e-12)) {
      const double target = std::min({next_row, next_frame, end});
      const auto begin = WallClock::now();
      // A frame's plastic strain rate is that of its last step (recorded over the interval).
      const bool frame_next = target >= next_frame * (1 - 1e-12) || target >= end * (1 - 1e-12);
      solver.record_plastic_strain_rate(frame_next);
      solver.advance_to(target);
      solver.record_plastic_strain_rate(false);
      solver_seconds += seconds_since(begin);
      const bool frame_due =
          solver.time() >= next_frame * (1 - 1e-12) || solver.time() >= end * (1 - 1e-12);
      record(frame_due);
      while (next_row <= solver.time() * (1 + 1e-12)) next_row += row_interval;
      while (next_frame <= solver.time() * (1 + 1e-12)) next_frame += frame_interval;
      const auto now = WallClock::now();
      if (now - last_progress > std::chrono::seconds(2)) {
        const std::string fields = fmt::format("time_s={:.6e} steps={} particles={}", solver.time(),
                                               solver.step_count(), solver.particle_count());
        spdlog::info("progress {}", fields);
        report_progress(fields);
        last_progress = now;
      }
    }
  } catch (const std::exception& error) {
    // The last good state of a numerical failure, the rows kept, summary.json with the reason.
    const bool numerical = dynamic_cast<const NumericalError*>(&error) != nullptr;
    if (numerical) spdlog::error("{}", error.what());
    io::record_failure(summary, error);
    try {
      if (numerical) particles.write_last_good(solver.time(), solver.to_host());
      particles.flush();
      energy.flush();
      finish(summary["status"].get<std::string>());
    } catch (const std::exception& also) {
      spdlog::warn("outputs after the failure: {}", also.what());
    }
    throw;
  }
  summary["exit_code"] = 0;
  finish("completed");
  spdlog::info("sph: {} steps to t = {} in {} ({} a step); outputs in {}",
               count_text(double(solver.step_count())), with_unit(solver.time(), "s"),
               with_unit(solver_seconds, "s"),
               with_unit(solver_seconds / std::max<double>(1, double(solver.step_count())), "s"),
               out_dir);
  return 0;
}

}  // namespace

int run_standalone(const Config& config, const Backend& backend, const std::string& out_dir,
                   std::uint64_t scene_hash) {
  if (config.precision == "float") return run<float>(config, backend, out_dir, scene_hash);
  return run<double>(config, backend, out_dir, scene_hash);
}

}  // namespace cosim::sph
