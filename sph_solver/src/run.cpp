// The standalone run loop and its output files (through cosim_io): probes and energies every
// output interval, VTU frames every frame interval, summary.json at the end or on failure.
#include "cosim/sph/run.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>

#include "cosim/core/errors.hpp"
#include "cosim/io/csv_writer.hpp"
#include "cosim/io/summary_json.hpp"
#include "cosim/io/vtk_writer.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph {

namespace {

std::string unit_of(const std::string& field) {
  if (field == "temperature") return "K";
  if (field == "velocity_x" || field == "velocity_y") return "m/s";
  if (field == "plastic_strain") return "1";
  if (field == "position_x" || field == "position_y") return "m";
  if (field == "density") return "kg/m3";
  return "Pa";  // stresses and pressure
}

double probe_value(const HostParticles& p, std::size_t i, const std::string& field) {
  if (field == "temperature") return p.temperature[i];
  if (field == "pressure") return p.pressure[i];
  if (field == "stress_xx") return p.stress_xx(i);
  if (field == "stress_yy") return p.stress_yy(i);
  if (field == "stress_xy") return p.sxy[i];
  if (field == "stress_zz") return p.stress_zz(i);
  if (field == "von_mises") return p.von_mises(i);
  if (field == "velocity_x") return p.vx[i];
  if (field == "velocity_y") return p.vy[i];
  if (field == "plastic_strain") return p.plastic_strain[i];
  if (field == "position_x") return p.x[i];
  if (field == "position_y") return p.y[i];
  if (field == "density") return p.density[i];
  throw InternalError("sph: unknown probe field " + field);
}

void write_frame(const std::string& path, const HostParticles& p) {
  const std::size_t n = p.size();
  std::vector<double> velocity(2 * n), stress(4 * n), von_mises(n), id(n);
  for (std::size_t i = 0; i < n; ++i) {
    velocity[2 * i] = p.vx[i];
    velocity[2 * i + 1] = p.vy[i];
    stress[4 * i] = p.stress_xx(i);
    stress[4 * i + 1] = p.stress_yy(i);
    stress[4 * i + 2] = p.sxy[i];
    stress[4 * i + 3] = p.stress_zz(i);
    von_mises[i] = p.von_mises(i);
    id[i] = double(p.id[i]);
  }
  io::write_point_cloud_vtu(path, p.x, p.y,
                            {{"velocity", "m/s", 2, velocity},
                             {"stress_xx_yy_xy_zz", "Pa", 4, stress},
                             {"pressure", "Pa", 1, p.pressure},
                             {"von_mises", "Pa", 1, von_mises},
                             {"plastic_strain", "1", 1, p.plastic_strain},
                             {"temperature", "K", 1, p.temperature},
                             {"density", "kg/m3", 1, p.density},
                             {"id", "1", 1, id}});
}

template <class Real>
int run(const Config& config, const Backend& backend, const std::string& out_dir,
        std::uint64_t scene_hash) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  const auto wall_start = std::chrono::steady_clock::now();
  Solver<Real> solver(config, backend);

  // Probes follow the particle nearest to their position at t = 0.
  std::vector<std::uint32_t> probe_ids;
  {
    const HostParticles p = solver.to_host();
    for (const Probe& probe : config.probes) {
      std::size_t best = 0;
      double best_distance = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double d = std::hypot(p.x[i] - probe.position[0], p.y[i] - probe.position[1]);
        if (d < best_distance) best_distance = d, best = i;
      }
      probe_ids.push_back(p.id[best]);
    }
  }
  std::vector<io::Column> probe_columns = {{"time", "s"}};
  for (const Probe& probe : config.probes)
    probe_columns.push_back({probe.name, unit_of(probe.field)});
  io::CsvWriter probes((fs::path(out_dir) / "probes.csv").string(), probe_columns);
  io::CsvWriter energy((fs::path(out_dir) / "energy.csv").string(),
                       {{"time", "s"},
                        {"kinetic", "J/m"},
                        {"elastic", "J/m"},
                        {"plastic_work", "J/m"},
                        {"thermal", "J/m"},
                        {"kinetic_plus_elastic_plus_thermal", "J/m"}});
  io::PvdSeries series((fs::path(out_dir) / "particles.pvd").string());
  int frame = 0;
  auto record = [&](bool with_frame, const char* frame_name = nullptr) {
    const HostParticles p = solver.to_host();
    std::map<std::uint32_t, std::size_t> where;
    for (std::size_t i = 0; i < p.size(); ++i) where[p.id[i]] = i;
    std::vector<double> row = {solver.time()};
    for (std::size_t k = 0; k < config.probes.size(); ++k) {
      const auto found = where.find(probe_ids[k]);
      row.push_back(found == where.end() ? std::numeric_limits<double>::quiet_NaN()
                                         : probe_value(p, found->second, config.probes[k].field));
    }
    probes.write_row(row);
    const Energies e = solver.energies();
    energy.write_row({solver.time(), e.kinetic, e.elastic, e.plastic_work, e.thermal,
                      e.kinetic + e.elastic + e.thermal});
    probes.flush();
    energy.flush();
    if (with_frame) {
      char name[64];
      if (frame_name)
        std::snprintf(name, sizeof name, "%s", frame_name);
      else
        std::snprintf(name, sizeof name, "particles_%04d.vtu", frame++);
      write_frame((fs::path(out_dir) / name).string(), p);
      series.add(solver.time(), name);
    }
  };

  const double end = config.end_time;
  const double row_interval = config.output.interval > 0 ? config.output.interval : end / 100;
  const double frame_interval =
      config.output.frame_interval > 0 ? config.output.frame_interval : end;
  double next_row = row_interval, next_frame = frame_interval;
  record(true);
  double solver_seconds = 0;
  auto last_progress = std::chrono::steady_clock::now();
  nlohmann::json summary = io::summary_header("sph_solver", config.name, scene_hash);
  auto finish = [&](const std::string& status) {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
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
    while (solver.time() < end * (1 - 1e-12)) {
      const double target = std::min({next_row, next_frame, end});
      const auto begin = std::chrono::steady_clock::now();
      solver.advance_to(target);
      solver_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
      const bool frame_due =
          solver.time() >= next_frame * (1 - 1e-12) || solver.time() >= end * (1 - 1e-12);
      record(frame_due);
      while (next_row <= solver.time() * (1 + 1e-12)) next_row += row_interval;
      while (next_frame <= solver.time() * (1 + 1e-12)) next_frame += frame_interval;
      const auto now = std::chrono::steady_clock::now();
      if (now - last_progress > std::chrono::seconds(2)) {
        spdlog::info("progress time_s={:.6e} steps={} particles={}", solver.time(),
                     solver.step_count(), solver.particle_count());
        last_progress = now;
      }
    }
  } catch (const NumericalError& error) {
    spdlog::error("{}", error.what());
    record(true, "particles_last_good.vtu");
    summary["failure"] = error.what();
    finish("numerical_failure");
    throw;
  }
  finish("completed");
  spdlog::info("sph: {} steps to t = {:.6e} s in {:.3f} s ({:.3f} us/step); outputs in {}",
               solver.step_count(), solver.time(), solver_seconds,
               1e6 * solver_seconds / std::max<double>(1, double(solver.step_count())), out_dir);
  return 0;
}

}  // namespace

int run_standalone(const Config& config, const Backend& backend, const std::string& out_dir,
                   std::uint64_t scene_hash) {
  if (config.precision == "float") return run<float>(config, backend, out_dir, scene_hash);
  return run<double>(config, backend, out_dir, scene_hash);
}

}  // namespace cosim::sph
