// The small per-particle passes of the coupled SPH run around the contact step (one source for
// the CPU and CUDA backends): the weights and shares of the energy-defect correction spread over
// the particles in thermal contact, the closing step's zeroed loads.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"

namespace cosim::sph::coupled {

// values[i] = 0.
void fill_zero(const Backend& backend, std::size_t n, double* values);

// weight[i] = |heat[i]|; returns sum_i |heat[i]| (one reduction).
double contact_weights(const Backend& backend, std::size_t n, const double* heat, double* weight);

// The room particle i's temperature has for heat of the given sign within [floor, ceiling] [K]:
// weight[i] = m_i cp (ceiling - T_i) for heat in (T_i - floor for heat out), 0 for a held
// temperature or one already at the bound; m_i cp where that bound is infinite. Returns the sum
// (one reduction): spread in proportion to these weights, heat up to the sum fits everywhere.
double room_weights(const Backend& backend, std::size_t n, const double* temperature,
                    const double* mass, const std::uint8_t* flags, std::uint8_t fixed_flag,
                    double specific_heat, double floor, double ceiling, bool heat_in,
                    double* weight);

// share[i] = amount * weight[i] / weight_sum [J/m]: `amount` spread over the particles in
// proportion to their weights (the contact heat rates).
void spread_by_weight(const Backend& backend, std::size_t n, const double* weight,
                      double weight_sum, double amount, double* share);

}  // namespace cosim::sph::coupled
