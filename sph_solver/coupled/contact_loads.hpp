// The small per-particle passes of the coupled SPH run around the contact step (one source for
// the CPU and CUDA backends): friction added to the external force, and the energy-defect
// correction spread over the particles in thermal contact.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"

namespace cosim::sph::coupled {

// force += friction, per particle (backend memory).
void add_friction(const Backend& backend, std::size_t n, double* force_x, double* force_y,
                  const double* friction_x, const double* friction_y);

// The friction history follows the particles through the solver's reorderings by their id:
// by_position[i] = by_id[id[i]] (gather) and back (scatter), for both components.
void gather_by_id(const Backend& backend, std::size_t n, const std::uint32_t* id,
                  const double* by_id_x, const double* by_id_y, double* by_position_x,
                  double* by_position_y);
void scatter_by_id(const Backend& backend, std::size_t n, const std::uint32_t* id,
                   const double* by_position_x, const double* by_position_y, double* by_id_x,
                   double* by_id_y);

// values[i] = 0.
void fill_zero(const Backend& backend, std::size_t n, double* values);

// weight[i] = |heat[i]|; returns sum_i |heat[i]| (one reduction).
double contact_weights(const Backend& backend, std::size_t n, const double* heat, double* weight);

// heat[i] = (keep ? heat[i] : 0) + rate * weight[i] / weight_sum: `rate` [W/m] spread over the
// particles in proportion to their contact heat rate.
void add_spread_heat(const Backend& backend, std::size_t n, double* heat, const double* weight,
                     double weight_sum, double rate, bool keep);

}  // namespace cosim::sph::coupled
