// The forward-Euler time step checked at the door: the stability bound of the tool's operator with
// its contact at the largest the scene allows, so that the first refusal names the true bound.
#pragma once

#include "cosim/fem/tool_model.hpp"

namespace cosim::fem {

// [s] The forward-Euler bound (Gershgorin, ThermalSolver::explicit_stability_bound) with every
// contact group in full contact at the scene's conductance (FemConfig::contact_conductance, exact
// P1 integrals) and the prescribed contact of a standalone run; infinite for an implicit scheme's
// operator without contact rows.
double explicit_bound_at_full_contact(const ToolModel& model);

// For forward Euler: InputError naming fem.time_step, fem.scheme and the conductance when the
// time step is above explicit_bound_at_full_contact; returns that bound (infinity for the
// implicit schemes, which are not checked).
double check_explicit_time_step(const ToolModel& model);

}  // namespace cosim::fem
