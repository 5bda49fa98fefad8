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

// Two adjacent reals as one vector load on the GPU (16 bytes in double, 8 in float; `at` is
// aligned to twice the size of Real), two loads on the CPU.
template <class Real>
COSIM_HD inline void load_two(const Real* at, Real& a, Real& b) {
#if defined(__CUDA_ARCH__)
  if constexpr (sizeof(Real) == 8) {
    const double2 v = *reinterpret_cast<const double2*>(at);
    a = v.x, b = v.y;
  } else {
    const float2 v = *reinterpret_cast<const float2*>(at);
    a = v.x, b = v.y;
  }
#else
  a = at[0], b = at[1];
#endif
}

// The packed records of all particles, stored field by field (field f of particle i at
// data[f * stride + i]): the lanes of a group read neighbours j, j+1, ... that sit together in
// memory, so one field of 8 neighbours is one or two 32-byte sectors, where a 128-byte record per
// particle cost a cache line per lane and field pair (loop B was bound by L1 wavefronts).
// Paired (the "pairs" loop variant): fields in pairs, (x, y) (vx, vy) (mass, density)
// (stress_xx, stress_yy) (stress_xy, artificial_xx) (artificial_yy, artificial_xy)
// (temperature, volume), pair p of particle i at data[2 p stride + 2 i]: one vector load per
// pair, half the load instructions, neighbours j, j+1 still in the same sectors.
template <class Real>
struct PackedRecords {
  Real* data = nullptr;
  std::size_t stride = 0;  // particles the storage holds
  bool paired = false;

  // Where field f of particle i sits (Paired: the layout known at compile time).
  template <bool Paired>
  COSIM_HD std::size_t at_as(std::size_t field, std::size_t i) const {
    return Paired ? (field & ~std::size_t(1)) * stride + 2 * i + (field & 1) : field * stride + i;
  }
  template <bool Paired>
  COSIM_HD PackedParticle<Real> load_as(std::size_t i) const {
    if constexpr (Paired) {
      PackedParticle<Real> p;
      const Real* d = data + 2 * i;
      const std::size_t s = 2 * stride;
      load_two(d, p.x, p.y);
      load_two(d + s, p.vx, p.vy);
      load_two(d + 2 * s, p.mass, p.density);
      load_two(d + 3 * s, p.stress_xx, p.stress_yy);
      load_two(d + 4 * s, p.stress_xy, p.artificial_xx);
      load_two(d + 5 * s, p.artificial_yy, p.artificial_xy);
      load_two(d + 6 * s, p.temperature, p.volume);
      return p;
    } else {
      const Real* d = data + i;
      const std::size_t s = stride;
      return {d[0],     d[s],     d[2 * s], d[3 * s],  d[4 * s],  d[5 * s],  d[6 * s],
              d[7 * s], d[8 * s], d[9 * s], d[10 * s], d[11 * s], d[12 * s], d[13 * s]};
    }
  }
  COSIM_HD PackedParticle<Real> load(std::size_t i) const {
    return paired ? load_as<true>(i) : load_as<false>(i);
  }
  template <bool Paired>
  COSIM_HD void store_as(std::size_t i, const PackedParticle<Real>& p) const {
    Real* d = data;
    auto at = [&](std::size_t field) { return at_as<Paired>(field, i); };
    d[at(0)] = p.x, d[at(1)] = p.y, d[at(2)] = p.vx, d[at(3)] = p.vy, d[at(4)] = p.mass;
    d[at(5)] = p.density, d[at(6)] = p.stress_xx, d[at(7)] = p.stress_yy;
    d[at(8)] = p.stress_xy, d[at(9)] = p.artificial_xx, d[at(10)] = p.artificial_yy;
    d[at(11)] = p.artificial_xy, d[at(12)] = p.temperature, d[at(13)] = p.volume;
  }
  COSIM_HD void store(std::size_t i, const PackedParticle<Real>& p) const {
    paired ? store_as<true>(i, p) : store_as<false>(i, p);
  }
  COSIM_HD void store_velocity(std::size_t i, Real vx, Real vy) const {
    data[paired ? at_as<true>(2, i) : at_as<false>(2, i)] = vx;
    data[paired ? at_as<true>(3, i) : at_as<false>(3, i)] = vy;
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
