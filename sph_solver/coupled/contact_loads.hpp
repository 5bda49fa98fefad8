// The small per-particle passes of the coupled SPH run around the contact step (one source for
// the CPU and CUDA backends): the energy-defect correction spread over the particles in thermal
// contact (and the most it changes one particle's temperature), the closing step's zeroed loads.
#pragma once

#include <cstddef>
#include <cstdint>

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

// The largest weight[i] / mass[i] [1/kg m] over the particles whose temperature is not held
// (flags[i] & fixed_flag == 0; flags null: none held), which add_spread_heat's heat warms (or
// cools) the most per unit heat capacity; weight is overwritten (one reduction).
double largest_weight_per_mass(const Backend& backend, std::size_t n, double* weight,
                               const double* mass, const std::uint8_t* flags,
                               std::uint8_t fixed_flag);

}  // namespace cosim::sph::coupled
