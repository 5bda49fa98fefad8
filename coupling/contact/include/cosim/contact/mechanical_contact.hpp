// The mechanical contact law on the particle side, on host and device: the penalty normal force
// and Coulomb friction with the trial-force regularisation of the LS-DYNA manual, and the
// friction power that turns into heat.
#pragma once

#include "cosim/contact/segment_geometry.hpp"
#include "cosim/core/host_device.hpp"

namespace cosim::contact {

// f_cont = kappa m g_N / dt^2 n [N/m]: the force that would push a free particle of mass m out
// by kappa g_N in one step. penetration g_N >= 0 [m], mass per unit depth [kg/m].
COSIM_HD inline Vec2 penalty_force(double penalty_stiffness, double mass, double penetration,
                                   double dt, Vec2 escape_normal) {
  return (penalty_stiffness * mass * penetration / (dt * dt)) * escape_normal;
}

// The part of v tangential to the unit normal n: v - (v . n) n (as a vector, not per component).
COSIM_HD inline Vec2 tangential_part(Vec2 v, Vec2 n) { return v - dot(v, n) * n; }

struct FrictionForce {
  Vec2 force;  // [N/m] on the particle
  bool slipping = false;
};

// Coulomb friction with the trial force f* = f_old,t - m v_s / dt, where f_old,t is the previous
// step's friction force projected on the current tangent (the normal may have turned) and v_s the
// tangential velocity of the particle relative to the tool: stick (f = f*) while
// |f*| <= mu |f_cont|, else slip at f = mu |f_cont| f* / |f*|.
COSIM_HD inline FrictionForce coulomb_friction(Vec2 previous_force, Vec2 tangential_velocity,
                                               Vec2 normal, double mass, double dt,
                                               double friction_coefficient,
                                               double normal_force_magnitude) {
  const Vec2 trial = tangential_part(previous_force, normal) - (mass / dt) * tangential_velocity;
  const double limit = friction_coefficient * normal_force_magnitude;
  const double magnitude = norm(trial);
  FrictionForce result;
  if (magnitude <= limit) {
    result.force = trial;
  } else {
    result.force = (limit / magnitude) * trial;
    result.slipping = true;
  }
  return result;
}

// The friction power that becomes heat: eta |f_fri . v_s| [W/m].
COSIM_HD inline double friction_power(double friction_heat_fraction, Vec2 friction,
                                      Vec2 tangential_velocity) {
  return friction_heat_fraction * fabs(dot(friction, tangential_velocity));
}

}  // namespace cosim::contact
