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

double room_weights(const Backend& backend, std::size_t n, const double* temperature,
                    const double* mass, const std::uint8_t* flags, std::uint8_t fixed_flag,
                    double specific_heat, double floor, double ceiling, bool heat_in,
                    double* weight) {
  const double bound = heat_in ? ceiling : floor;
  const bool unbounded = std::isinf(bound);
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    const bool held = flags && (flags[i] & fixed_flag) != 0;
    const double room =
        unbounded ? 1.0 : fmax(0.0, heat_in ? bound - temperature[i] : temperature[i] - bound);
    weight[i] = held ? 0.0 : mass[i] * specific_heat * room;
  });
  return reduce_sum(backend, weight, n);
}

void spread_by_weight(const Backend& backend, std::size_t n, const double* weight,
                      double weight_sum, double amount, double* share) {
  const double per_weight = amount / weight_sum;
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) { share[i] = per_weight * weight[i]; });
}

}  // namespace cosim::sph::coupled
