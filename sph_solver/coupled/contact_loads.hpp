// The small per-particle passes of the coupled SPH run around the contact step (one source for
// the CPU and CUDA backends): the energy-defect correction spread over the particles in thermal
// contact, and the closing step's zeroed loads.
#pragma once

#include <cstddef>

#include "cosim/core/backend.hpp"

namespace cosim::sph::coupled {

// values[i] = 0.
void fill_zero(const Backend& backend, std::size_t n, double* values);

// weight[i] = |heat[i]|; returns sum_i |heat[i]| (one reduction).
double contact_weights(const Backend& backend, std::size_t n, const double* heat, double* weight);

// heat[i] = (keep ? heat[i] : 0) + rate * weight[i] / weight_sum: `rate` [W/m] spread over the
// particles in proportion to their contact heat rate.
void add_spread_heat(const Backend& backend, std::size_t n, double* heat, const double* weight,
                     double weight_sum, double rate, bool keep);

}  // namespace cosim::sph::coupled
