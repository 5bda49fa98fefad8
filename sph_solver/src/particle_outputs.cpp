// Probes and VTU frames of the particles (cosim/sph/particle_outputs.hpp).
#include "cosim/sph/particle_outputs.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "cosim/core/errors.hpp"

namespace cosim::sph {

namespace fs = std::filesystem;

std::string probe_unit(const std::string& field) {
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

namespace {

std::vector<io::Column> probe_columns(const Config& config) {
  std::vector<io::Column> columns = {{"time", "s"}};
  for (const Probe& probe : config.probes) columns.push_back({probe.name, probe_unit(probe.field)});
  return columns;
}

}  // namespace

ParticleOutputs::ParticleOutputs(const Config& config, const HostParticles& initial,
                                 const std::string& out_dir)
    : config_(config),
      out_dir_(out_dir),
      probes_((fs::path(out_dir) / "probes.csv").string(), probe_columns(config)),
      series_((fs::path(out_dir) / "particles.pvd").string()) {
  for (const Probe& probe : config.probes) {
    std::size_t best = 0;
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < initial.size(); ++i) {
      const double d =
          std::hypot(initial.x[i] - probe.position[0], initial.y[i] - probe.position[1]);
      if (d < best_distance) best_distance = d, best = i;
    }
    probe_ids_.push_back(initial.id[best]);
  }
}

void ParticleOutputs::write_probes(double time, const HostParticles& p) {
  std::vector<double> row = {time};
  if (!probe_ids_.empty()) {
    std::vector<std::int64_t> where;  // particle id -> index (ids are the indices at t = 0)
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.id[i] >= where.size()) where.resize(std::size_t(p.id[i]) + 1, -1);
      where[p.id[i]] = std::int64_t(i);
    }
    for (std::size_t k = 0; k < probe_ids_.size(); ++k) {
      const std::uint32_t id = probe_ids_[k];
      const std::int64_t i = id < where.size() ? where[id] : -1;
      row.push_back(i < 0 ? std::numeric_limits<double>::quiet_NaN()
                          : probe_value(p, std::size_t(i), config_.probes[k].field));
    }
  }
  probes_.write_row(row);
}

void ParticleOutputs::frame_file(double time, const HostParticles& p, const std::string& name) {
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
  std::vector<double> rate = p.plastic_strain_rate;
  rate.resize(n, 0.0);
  io::write_point_cloud_vtu((fs::path(out_dir_) / name).string(), p.x, p.y,
                            {{"velocity", "m/s", 2, velocity},
                             {"stress_xx_yy_xy_zz", "Pa", 4, stress},
                             {"pressure", "Pa", 1, p.pressure},
                             {"von_mises", "Pa", 1, von_mises},
                             {"plastic_strain", "1", 1, p.plastic_strain},
                             {"plastic_strain_rate", "1/s", 1, rate},
                             {"temperature", "K", 1, p.temperature},
                             {"density", "kg/m3", 1, p.density},
                             {"id", "1", 1, id}},
                            io::VtkEncoding::binary_float32);
  series_.add(time, name);
}

void ParticleOutputs::write_frame(double time, const HostParticles& p) {
  char name[64];
  std::snprintf(name, sizeof name, "particles_%04d.vtu", next_frame_++);
  frame_file(time, p, name);
}

void ParticleOutputs::write_last_good(double time, const HostParticles& p) {
  frame_file(time, p, "particles_last_good.vtu");
}

}  // namespace cosim::sph
