// The small per-particle passes of the coupled SPH run around the contact step (forall kernels).
#include "contact_loads.hpp"

#include <cmath>

#include "cosim/core/forall.hpp"
#include "cosim/core/primitives.hpp"

namespace cosim::sph::coupled {

void add_friction(const Backend& backend, std::size_t n, double* force_x, double* force_y,
                  const double* friction_x, const double* friction_y) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    force_x[i] += friction_x[i];
    force_y[i] += friction_y[i];
  });
}

void gather_by_id(const Backend& backend, std::size_t n, const std::uint32_t* id,
                  const double* by_id_x, const double* by_id_y, double* by_position_x,
                  double* by_position_y) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    by_position_x[i] = by_id_x[id[i]];
    by_position_y[i] = by_id_y[id[i]];
  });
}

void scatter_by_id(const Backend& backend, std::size_t n, const std::uint32_t* id,
                   const double* by_position_x, const double* by_position_y, double* by_id_x,
                   double* by_id_y) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    by_id_x[id[i]] = by_position_x[i];
    by_id_y[id[i]] = by_position_y[i];
  });
}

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

}  // namespace cosim::sph::coupled
