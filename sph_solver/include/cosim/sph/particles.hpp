// The particle state as a struct of arrays on one backend, the packed per-particle record the
// neighbour loops read, and a host copy of the state for output and tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cosim/core/device_array.hpp"
#include "cosim/core/host_device.hpp"

namespace cosim::sph {

// Flags per particle.
inline constexpr std::uint8_t prescribed_velocity_flag = 1;  // v = v0 + G x of its group
inline constexpr std::uint8_t fixed_temperature_flag = 2;    // T held at its initial value

// What one particle shows its neighbours (14 reals). stress_* is sigma / rho^2, artificial_* is
// R / rho^2-scaled artificial stress (Gray, Monaghan and Swift), both per particle; volume is
// mass / density, divided once per particle instead of once per pair (the "lean" loops).
template <class Real>
struct PackedParticle {
  Real x, y, vx, vy;
  Real mass, density;
  Real stress_xx, stress_yy, stress_xy;
  Real artificial_xx, artificial_yy, artificial_xy;
  Real temperature;
  Real volume;
};
inline constexpr std::size_t packed_fields = 14;

// The packed records of all particles, stored field by field (field f of particle i at
// data[f * stride + i]): the lanes of a group read neighbours j, j+1, ... that sit together in
// memory, so one field of 8 neighbours is one or two 32-byte sectors, where a 128-byte record per
// particle cost a cache line per lane and field pair (loop B was bound by L1 wavefronts).
template <class Real>
struct PackedRecords {
  Real* data = nullptr;
  std::size_t stride = 0;  // particles the storage holds

  COSIM_HD PackedParticle<Real> load(std::size_t i) const {
    const Real* d = data + i;
    const std::size_t s = stride;
    return {d[0],     d[s],     d[2 * s], d[3 * s],  d[4 * s],  d[5 * s],  d[6 * s],
            d[7 * s], d[8 * s], d[9 * s], d[10 * s], d[11 * s], d[12 * s], d[13 * s]};
  }
  COSIM_HD void store(std::size_t i, const PackedParticle<Real>& p) const {
    Real* d = data + i;
    const std::size_t s = stride;
    d[0] = p.x, d[s] = p.y, d[2 * s] = p.vx, d[3 * s] = p.vy, d[4 * s] = p.mass;
    d[5 * s] = p.density, d[6 * s] = p.stress_xx, d[7 * s] = p.stress_yy;
    d[8 * s] = p.stress_xy, d[9 * s] = p.artificial_xx, d[10 * s] = p.artificial_yy;
    d[11 * s] = p.artificial_xy, d[12 * s] = p.temperature, d[13 * s] = p.volume;
  }
  COSIM_HD void store_velocity(std::size_t i, Real vx, Real vy) const {
    data[2 * stride + i] = vx;
    data[3 * stride + i] = vy;
  }
};

// The state, one array per field; arrays of modules that are off stay empty.
template <class Real>
struct ParticleArrays {
  DeviceArray<std::uint32_t> id;             // stable particle id (its index at t = 0)
  DeviceArray<std::uint8_t> flags;           // prescribed_velocity_flag | fixed_temperature_flag
  DeviceArray<std::uint8_t> velocity_group;  // index into the prescribed-velocity table
  DeviceArray<Real> x, y;                    // [m] position
  DeviceArray<Real> vx, vy;                  // [m/s] velocity, half a step ahead (leapfrog)
  DeviceArray<Real> ax, ay;                  // [m/s2] acceleration at the current positions
  DeviceArray<Real> density, mass;           // [kg/m3], [kg/m] per unit depth
  DeviceArray<Real> sxx, syy, sxy, szz;      // [Pa] deviatoric stress (deviatoric_stress)
  DeviceArray<Real> plastic_strain;          // [-] equivalent plastic strain (plasticity)
  DeviceArray<Real> plastic_work;            // [J/m] accumulated plastic work (plasticity)
  DeviceArray<Real> temperature;             // [K] (temperature modules)
  DeviceArray<Real> x_ref, y_ref;            // [m] positions when the neighbour list was built
};

// The state copied to the host, in double, velocities at the same time as the positions.
struct HostParticles {
  std::vector<std::uint32_t> id;
  std::vector<std::uint8_t> flags;
  std::vector<double> x, y, vx, vy, density, mass, pressure;
  std::vector<double> sxx, syy, sxy, szz;  // deviatoric stress [Pa] (zeros when off)
  std::vector<double> plastic_strain, plastic_work, temperature;
  std::vector<double> plastic_strain_rate;  // [1/s] of the last recorded step (else zeros)
  std::size_t size() const { return x.size(); }
  double von_mises(std::size_t i) const;  // sqrt(3/2 S:S) [Pa], Sxy counted twice
  double stress_xx(std::size_t i) const { return sxx[i] - pressure[i]; }  // sigma [Pa]
  double stress_yy(std::size_t i) const { return syy[i] - pressure[i]; }
  double stress_zz(std::size_t i) const { return szz[i] - pressure[i]; }
};

}  // namespace cosim::sph
