// The particles' energies summed on the backend (no copy of the state to the host): kinetic,
// elastic, plastic work, thermal and the body force's potential, over a range of particles (all, or
// those being removed).
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph {

// The state arrays the sums read (device pointers; stress, plastic work and temperature may be
// null where their module is off). Velocities are half a step ahead: v - kick_dt / 2 a is the
// velocity at the positions' time.
template <class Real>
struct EnergyInputs {
  const Real *mass, *density, *vx, *vy, *ax, *ay;
  const Real *sxx, *syy, *sxy, *szz, *plastic_work, *temperature;
  const Real *x, *y;             // positions [m]
  const std::uint8_t* flags;     // prescribed_velocity_flag: no body force
  double body_x, body_y;         // [m/s2] the body force g (0: none)
  double kick_dt;                // [s] the last kick's step
  double shear_modulus;          // G [Pa]
  double bulk_modulus;           // K [Pa]
  double sound_speed2;           // c0^2 [m2/s2], p = c0^2 (rho - rho0)
  double rest_density;           // rho0 [kg/m3]
  double specific_heat;          // cp [J/(kg K)]
  double reference_temperature;  // [K] the thermal energy's zero
  bool mechanics;                // the pressure's elastic energy p^2 / (2 K) counts
};

// Sums over particles [begin, end) [J/m]; `scratch` grows to 5 (end - begin) doubles.
template <class Real>
Energies sum_energies(const Backend& backend, const EnergyInputs<Real>& in, std::size_t begin,
                      std::size_t end, DeviceArray<double>& scratch);

}  // namespace cosim::sph
