// The contact library's loop contact (contact::LoopContact, SolverContact::plan_loop_step) inside
// the SPH solver's loops: the hook the solver takes (Solver::set_loop_contact), with the step
// the solver sees and the loops compiled with the contact (loop_contact.cpp).
#pragma once

#include <functional>

#include "cosim/contact/particle_contact.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph::coupled {

// One step's contact from the contact library: plan(view, loads, time at the step's end, dt).
using LoopContactPlan = std::function<contact::LoopContact(
    const ParticleView<double>&, const ExternalLoads<double>&, double time, double dt)>;

// A loop contact hook whose plan is `plan` (the contact's LoopContact kept until the next plan,
// as the step the solver's loops see) and whose kernels are the solver's loops compiled with
// contact::particle_contact; the caller sets finish (and save, restore) and the placement.
Solver<double>::LoopContactHook loop_contact_hook(LoopContactPlan plan);

}  // namespace cosim::sph::coupled
