// The contact seam of the step: the load arrays a hook or the loop contact adds to, the loop
// contact's finish, and the contact beside the force loop on its side stream.
// Included once, by solver.cpp (the Solver<float> and Solver<double> instantiations).
#pragma once

#include <type_traits>

#include "cosim/core/errors.hpp"
#include "force_loop.hpp"
#include "solver_state.hpp"

namespace cosim::sph {

// The load arrays the hook or the loop contact add to, once: zero from here on between steps
// (loop B zeroes what it used).
template <class Real>
void Solver<Real>::State::allocate_loads() {
  if (!external_fx.empty()) return;
  const std::size_t n = particles.x.size();
  external_fx = DeviceArray<Real>(backend, n);
  external_fy = DeviceArray<Real>(backend, n);
  external_heat = DeviceArray<Real>(backend, n);
  zero_loads();
}

template <class Real>
void Solver<Real>::State::zero_loads() {
  external_fx.set_zero();
  external_fy.set_zero();
  external_heat.set_zero();
}

// The loop contact's finish, once its contact is done and before its loads are used.
template <class Real>
void Solver<Real>::State::finish_loop_contact() {
  try {
    loop_contact.finish();
  } catch (...) {  // the contact added loads: they must not stay for a later step
    zero_loads();
    throw;
  }
}

// LoopContactPlacement::beside_force_loop, after loop A: the plan, and the contact of the
// listed particles launched on the side stream by the owner's kernels: with their loop B update
// when the loads are final at the contact (contact_and_force_loop_update), else alone
// (contact_beside_force_loop, its loads applied after loop B and finish).
template <class Real>
LoopContactStep Solver<Real>::State::start_contact_beside_loop_b(
    const ExternalLoads<Real>& load_arrays, double step_dt) {
  if constexpr (!std::is_same_v<Real, double>) {
    throw InternalError("sph: the contact beside the force loop needs double precision");
  } else {
    const LoopContactStep contact = loop_contact.plan(view(), load_arrays, time + step_dt, step_dt);
    if (contact.active) {
      contact_stream->fork();
      // The last of what the contact must follow, joined into the side stream; the main stream
      // does not wait for it.
      if (contact.order_on) contact.order_on(contact.pending, contact_stream->side());
      if (contact.loads_final)
        contact_kernels->contact_and_force_loop_update(
            contact_stream->side(), prm, fields(), lists(), records(packed_b), records(packed_a),
            contact.body, load_arrays.force_x, load_arrays.force_y, load_arrays.heat,
            failure.data(), step_dt, lanes);
      else
        contact_kernels->contact_beside_force_loop(contact_stream->side(), contact.body,
                                                   records(packed_b));
    }
    return contact;
  }
}

// After loop B and the join: the listed particles' loads applied (apply_contact_loads).
template <class Real>
void Solver<Real>::State::apply_contact_loads_beside(const LoopContactStep& contact,
                                                     double step_dt) {
  if constexpr (std::is_same_v<Real, double>)
    apply_contact_loads(backend, prm, fields(), records(packed_a), contact, external_fx.data(),
                        external_fy.data(), external_heat.data(), failure.data(), step_dt);
}

}  // namespace cosim::sph
