// The SPH solver as the contact library sees it (the library knows no solver): its particles as
// contact::SolverParticles, and the motion bound its neighbour builds guarantee.
#pragma once

#include <cstdint>

#include "cosim/contact/near_list.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph::coupled {

// Between neighbour builds no particle moves more than half the Verlet skin from its place at the
// build (the solver flags skin_exceeded otherwise), and the builds count the reorderings: the
// bound the contact's near list may rely on. Relative slack 1e-6: the solver compares in its own
// precision (float rounds at 6e-8).
template <class Real>
contact::ParticleMotionBound motion_bound(const Solver<Real>& solver) {
  contact::ParticleMotionBound bound;
  bound.epoch = std::uint64_t(solver.statistics().neighbour_builds);
  bound.displacement =
      0.5 * solver.config().numerics.skin_over_dx * solver.config().dx * (1.0 + 1e-6);
  return bound;
}

// The solver's particles (device pointers of its view) as the contact takes them;
// fixed_flag: the flag bit of a particle whose temperature the solver holds (0: none
// is held for the contact).
template <class Real>
contact::SolverParticles<Real> contact_particles(const ParticleView<Real>& view,
                                                 std::uint8_t fixed_flag = 0) {
  contact::SolverParticles<Real> s;
  s.count = view.count;
  s.id = view.id;
  s.x = view.x;
  s.y = view.y;
  s.velocity_x = view.vx;
  s.velocity_y = view.vy;
  s.mass = view.mass;
  s.temperature = view.temperature;
  s.flags = view.flags;
  s.fixed_temperature_flag = fixed_flag;
  return s;
}

}  // namespace cosim::sph::coupled
