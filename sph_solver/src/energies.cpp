// The particles' energies summed on the backend (energies.hpp): one pass writes each particle's
// five terms, five reductions sum them.
#include "energies.hpp"

#include "cosim/core/forall.hpp"
#include "cosim/core/primitives.hpp"

namespace cosim::sph {

template <class Real>
Energies sum_energies(const Backend& backend, const EnergyInputs<Real>& in, std::size_t begin,
                      std::size_t end, DeviceArray<double>& scratch) {
  Energies e;
  if (end <= begin) return e;
  const std::size_t n = end - begin;
  if (scratch.size() < 5 * n) scratch = DeviceArray<double>(backend, 5 * n);
  double* out = scratch.data();
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t k) {
    const std::size_t i = begin + k;
    const double mass = in.mass[i], density = in.density[i];
    const double vx = double(in.vx[i]) - 0.5 * in.kick_dt * double(in.ax[i]);
    const double vy = double(in.vy[i]) - 0.5 * in.kick_dt * double(in.ay[i]);
    double elastic = 0;
    if (in.mechanics) {
      const double pressure = in.sound_speed2 * (density - in.rest_density);
      elastic = pressure * pressure / (2 * in.bulk_modulus);
    }
    if (in.sxx) {
      const double sxx = in.sxx[i], syy = in.syy[i], sxy = in.sxy[i], szz = in.szz[i];
      elastic += (sxx * sxx + syy * syy + szz * szz + 2 * sxy * sxy) / (4 * in.shear_modulus);
    }
    elastic *= mass / density;
    out[k] = 0.5 * mass * (vx * vx + vy * vy);
    out[n + k] = elastic;
    out[2 * n + k] = in.plastic_work ? double(in.plastic_work[i]) : 0.0;
    out[3 * n + k] = in.temperature ? mass * in.specific_heat *
                                          (double(in.temperature[i]) - in.reference_temperature)
                                    : 0.0;
    const bool pulled =
        (in.body_x != 0 || in.body_y != 0) && !(in.flags[i] & prescribed_velocity_flag);
    out[4 * n + k] =
        pulled ? -mass * (in.body_x * double(in.x[i]) + in.body_y * double(in.y[i])) : 0.0;
  });
  e.kinetic = reduce_sum(backend, out, n);
  e.elastic = reduce_sum(backend, out + n, n);
  e.plastic_work = reduce_sum(backend, out + 2 * n, n);
  e.thermal = reduce_sum(backend, out + 3 * n, n);
  e.body_force_potential = reduce_sum(backend, out + 4 * n, n);
  return e;
}

template Energies sum_energies<float>(const Backend&, const EnergyInputs<float>&, std::size_t,
                                      std::size_t, DeviceArray<double>&);
template Energies sum_energies<double>(const Backend&, const EnergyInputs<double>&, std::size_t,
                                       std::size_t, DeviceArray<double>&);

}  // namespace cosim::sph
