// The small per-particle passes of the coupled SPH run around the contact step (forall kernels).
#include "contact_loads.hpp"

#include <cmath>

#include "cosim/core/forall.hpp"
#include "cosim/core/primitives.hpp"

namespace cosim::sph::coupled {

void fill_zero(const Backend& backend, std::size_t n, double* values) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) { values[i] = 0.0; });
}

double contact_weights(const Backend& backend, std::size_t n, const double* heat, double* weight) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) { weight[i] = fabs(heat[i]); });
  return reduce_sum(backend, weight, n);
}

void add_spread_heat(const Backend& backend, std::size_t n, double* heat, const double* weight,
                     double weight_sum, double rate, bool keep) {
  const double scale = rate / weight_sum;
  forall(backend, n,
         [=] COSIM_LAMBDA(std::size_t i) { heat[i] = (keep ? heat[i] : 0.0) + scale * weight[i]; });
}

double largest_weight_per_mass(const Backend& backend, std::size_t n, double* weight,
                               const double* mass, const std::uint8_t* flags,
                               std::uint8_t fixed_flag) {
  if (n == 0) return 0.0;
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    const bool held = flags && (flags[i] & fixed_flag) != 0;
    weight[i] = held ? 0.0 : weight[i] / mass[i];
  });
  return reduce_max(backend, weight, n);
}

}  // namespace cosim::sph::coupled
