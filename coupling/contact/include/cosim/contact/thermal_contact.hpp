// The thermal contact law on the particle side, on host and device: the conduction between a
// particle and the tool at its projection point, and its exact (exponential) treatment over a
// step or window with the tool temperature held fixed.
#pragma once

#include <cmath>

#include "cosim/core/host_device.hpp"

namespace cosim::contact {

// T_tool(xi) = phi_a T_a + phi_b T_b [K], phi_a = 1 - phi_b.
COSIM_HD inline double tool_temperature_at(double weight_b, double node_a_temperature,
                                           double node_b_temperature) {
  return (1.0 - weight_b) * node_a_temperature + weight_b * node_b_temperature;
}

// Heat flowing out of the particle into the tool, Q = G (T_p - T_tool(xi)) [W/m], where
// G = hc l_p [W/(m K)] is the pair's conductance (or the effective one, below). The tool side
// receives the same Q through the node-to-surface terms of the interface data (WorkpieceToTool).
COSIM_HD inline double contact_heat_rate(double conductance, double particle_temperature,
                                         double weight_b, double node_a_temperature,
                                         double node_b_temperature) {
  return conductance * (particle_temperature -
                        tool_temperature_at(weight_b, node_a_temperature, node_b_temperature));
}

// The dimensionless stiffness x = hc l_p dt / (m_p cp) of the contact term over a time dt; the
// explicit update is stable only for x < 2 and monotone only for x <= 1.
COSIM_HD inline double contact_stiffness(double contact_conductance, double contact_length,
                                         double dt, double mass, double specific_heat) {
  return contact_conductance * contact_length * dt / (mass * specific_heat);
}

// (1 - e^-x) / x, 1 at x = 0, in (0, 1] for x >= 0; written with expm1 so small x keeps its digits.
COSIM_HD inline double exponential_factor(double x) {
  if (x == 0.0) return 1.0;
  return -expm1(-x) / x;
}

// The exact solution of m cp dT/dt = -hc l_p (T - T_tool) over dt with T_tool fixed:
// T_tool + (T_p - T_tool) e^-x. Unconditionally stable; clamped to [min, max] of the two so that
// round-off never takes it past either (it cannot be, mathematically).
COSIM_HD inline double relaxed_temperature(double particle_temperature, double tool_temperature,
                                           double x) {
  const double t = tool_temperature + (particle_temperature - tool_temperature) * exp(-x);
  const double lo = fmin(particle_temperature, tool_temperature);
  const double hi = fmax(particle_temperature, tool_temperature);
  return fmin(fmax(t, lo), hi);
}

// The conductance that makes the explicit heat rate G (T_p - T_tool) dt equal the exact heat
// m cp (T_p - T_tool)(1 - e^-x) of the step: G = hc l_p (1 - e^-x) / x. It never exceeds
// m cp / dt, so one step can at most bring the particle to the tool temperature. Both sides book
// the same G, so the exchange stays conservative (docs/contact.md).
COSIM_HD inline double effective_conductance(double contact_conductance, double contact_length,
                                             double dt, double mass, double specific_heat) {
  const double x = contact_stiffness(contact_conductance, contact_length, dt, mass, specific_heat);
  return contact_conductance * contact_length * exponential_factor(x);
}

}  // namespace cosim::contact
