// The parameters of the contact law, checked at the door, and how a scene's [contact] table
// gives them.
#pragma once

#include "cosim/core/scene.hpp"

namespace cosim::contact {

enum class ThermalUpdate {
  exponential,   // effective conductance hc l_p (1 - e^-x)/x: exact for a fixed tool temperature
  explicit_rate  // conductance hc l_p: forward Euler, stable only for x = hc dt/(rho cp dx) < 2
};

struct ContactParameters {
  double penalty_stiffness = 0.02;        // kappa [-]
  double friction_coefficient = 0.35;     // mu [-]
  double friction_heat_fraction = 1.0;    // eta [-]: share of friction work turned into heat
  double friction_heat_to_tool = 0.5;     // beta_fri [-]: the tool's share of the friction heat
  double contact_conductance = 0.0;       // hc [W/(m2 K)]; 0: no conduction
  double contact_length = 0.0;            // l_p [m]: a particle's contact length (the spacing dx)
  double thermal_contact_distance = 0.0;  // [m]: pairs within it are in thermal contact
  double specific_heat = 526.0;           // cp [J/(kg K)] of the particles
  ThermalUpdate thermal_update = ThermalUpdate::exponential;
};

// Throws cosim::InputError naming the first parameter out of its range.
void validate(const ContactParameters& parameters);

// Reads a [contact] table: penalty_stiffness, friction_coefficient, friction_heat_fraction,
// friction_heat_to_tool, conductance [W/(m2 K)], thermal_contact_distance [m] (default half the
// particle spacing), thermal_update ("exponential" or "explicit"). contact_length is the particle
// spacing and specific_heat the workpiece's, both given by the caller.
ContactParameters read_contact_parameters(const SceneSection& contact, double particle_spacing,
                                          double specific_heat);

}  // namespace cosim::contact
