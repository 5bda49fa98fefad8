// The solver's neighbour search: the sort by cell (and the removal of particles that left the
// domain), the Verlet list, the near lists and which of them the loops walk.
// Included once, by solver.cpp (the Solver<float> and Solver<double> instantiations).
#pragma once

#include <chrono>

#include "cosim/core/errors.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"
#include "log.hpp"
#include "particle_state.hpp"
#include "solver_state.hpp"

namespace cosim::sph {

template <class Real>
void Solver<Real>::State::rebuild_neighbours() {
  const auto begin = WallClock::now();
  const std::size_t inside = neighbours->sort(particles.x.data(), particles.y.data(), count);
  if (inside < count) {
    if (!config.domain.remove_leaving) {
      const std::uint32_t k = neighbours->first_outside();
      throw NumericalError(particle_message(k, "left the domain [sph.domain]"));
    }
    statistics.removed_particles += count - inside;
    log_info("sph: removed " + count_text(double(count - inside)) +
             " particle(s) that left the domain at t = " + with_unit(time, "s"));
  }
  const std::uint32_t* order = neighbours->order();
  for_each_array_pair(particles, scratch,
                      [&](auto& a, auto& b) { permute(backend, a, b, order, count); });
  for (std::size_t k = 0; k < partner_arrays.size(); ++k)
    permute(backend, partner_arrays[k], partner_scratch[k], order, count);
  permute(backend, plastic_strain_rate, plastic_strain_rate_scratch, order, count);
  if (inside < count) {  // the particles that left, now at the end: what they take with them
    const Energies gone = energies_of(inside, count);
    statistics.removed_energy.kinetic += gone.kinetic;
    statistics.removed_energy.elastic += gone.elastic;
    statistics.removed_energy.plastic_work += gone.plastic_work;
    statistics.removed_energy.thermal += gone.thermal;
    statistics.removed_energy.body_force_potential += gone.body_force_potential;
  }
  count = inside;
  neighbours->build(particles.x.data(), particles.y.data(), count,
                    Real(2 * config.smoothing_length() + config.numerics.skin_over_dx * config.dx));
  copy_positions(backend, particles.x.data(), particles.y.data(), particles.x_ref.data(),
                 particles.y_ref.data(), count);
  if (near_lists) {
    refresh_near();
    statistics.near_pairs = reduce_sum(backend, near_count.data(), count);  // synchronises
  }
  backend.synchronize();
  reordered_since_snapshot = true;
  statistics.neighbour_builds += 1;
  statistics.neighbour_pairs = neighbours->pair_count();
  statistics.neighbour_seconds += seconds_since(begin);
}

// Takes the near lists from the Verlet list at the current positions (no host wait).
template <class Real>
void Solver<Real>::State::refresh_near() {
  if (near_list.size() < neighbours->pair_count())
    near_list = DeviceArray<std::uint32_t>(backend, neighbours->pair_count());
  const double radius = 2 * config.smoothing_length() + near_margin;
  refresh_near_lists(backend, particles.x.data(), particles.y.data(), neighbours->offsets(),
                     neighbours->neighbours(), near_list.data(), near_end.data(), near_count.data(),
                     x_near.data(), y_near.data(), Real(radius * radius), count);
  near_travel = 0;
  statistics.near_refreshes += 1;
}

// The lists the loops walk.
template <class Real>
NeighbourLists Solver<Real>::State::lists() const {
  const std::uint32_t* offsets = neighbours->offsets();
  if (near_lists)
    return {offsets, near_end.data(), near_list.data(), neighbours->neighbours(),
            failure.data() + 1};
  return {offsets, offsets + 1, neighbours->neighbours()};
}

}  // namespace cosim::sph
