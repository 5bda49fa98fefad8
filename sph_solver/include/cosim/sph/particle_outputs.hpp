// The particle files of a run, standalone or coupled: probes.csv (the scene's particle probes),
// VTU frames listed in particles.pvd, and particles_last_good.vtu when a run stops on a failure.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cosim/io/csv_writer.hpp"
#include "cosim/io/vtk_writer.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/particles.hpp"

namespace cosim::sph {

// The unit of a probe field (probe_fields()).
std::string probe_unit(const std::string& field);
// A probe field's value of particle i.
double probe_value(const HostParticles& p, std::size_t i, const std::string& field);

class ParticleOutputs {
 public:
  // Opens probes.csv and particles.pvd in out_dir; each probe follows the particle nearest to its
  // position in `initial`.
  ParticleOutputs(const Config& config, const HostParticles& initial, const std::string& out_dir);

  // One row of probes.csv (a probe whose particle was removed reads NaN).
  void write_probes(double time, const HostParticles& p);
  // particles_NNNN.vtu, added to particles.pvd. Fields: velocity, stress (xx, yy, xy, zz),
  // pressure, von Mises, plastic strain, plastic strain rate, temperature, density, id.
  void write_frame(double time, const HostParticles& p);
  // particles_last_good.vtu, the state a failed run was left at, added to the series.
  void write_last_good(double time, const HostParticles& p);
  void flush() { probes_.flush(); }
  std::size_t frames() const noexcept { return series_.frame_count(); }

 private:
  void frame_file(double time, const HostParticles& p, const std::string& name);
  const Config& config_;
  std::string out_dir_;
  std::vector<std::uint32_t> probe_ids_;
  io::CsvWriter probes_;
  io::PvdSeries series_;
  int next_frame_ = 0;
};

}  // namespace cosim::sph
