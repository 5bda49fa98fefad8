// Range checks of the contact parameters and their reading from a scene's [contact] table.
#include "cosim/contact/contact_parameters.hpp"

#include <cmath>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::contact {

namespace {

void check(const char* name, double value, Range range, const char* unit) {
  if (!std::isfinite(value) || !range.contains(value))
    throw InputError(std::string("contact parameter ") + name + " = " + with_unit(value, unit) +
                     " is outside " + range.describe());
}

const Range penalty_range{0.0, 1.0, false, true};
const Range friction_range = Range::closed(0.0, 10.0);
const Range fraction_range = Range::closed(0.0, 1.0);
const Range conductance_range = Range::closed(0.0, 1e12);

}  // namespace

void validate(const ContactParameters& p) {
  check("penalty_stiffness", p.penalty_stiffness, penalty_range, "[-]");
  check("friction_coefficient", p.friction_coefficient, friction_range, "[-]");
  check("friction_heat_fraction", p.friction_heat_fraction, fraction_range, "[-]");
  check("friction_heat_to_tool", p.friction_heat_to_tool, fraction_range, "[-]");
  check("conductance", p.contact_conductance, conductance_range, "W/(m2 K)");
  check("contact_length", p.contact_length, Range::positive(), "m");
  check("thermal_contact_distance", p.thermal_contact_distance, Range::non_negative(), "m");
  check("specific_heat", p.specific_heat, Range::positive(), "J/(kg K)");
}

ContactParameters read_contact_parameters(const SceneSection& contact, double particle_spacing,
                                          double specific_heat) {
  ContactParameters p;
  p.penalty_stiffness =
      contact.number("penalty_stiffness", "-", penalty_range, p.penalty_stiffness);
  p.friction_coefficient =
      contact.number("friction_coefficient", "-", friction_range, p.friction_coefficient);
  p.friction_heat_fraction =
      contact.number("friction_heat_fraction", "-", fraction_range, p.friction_heat_fraction);
  p.friction_heat_to_tool =
      contact.number("friction_heat_to_tool", "-", fraction_range, p.friction_heat_to_tool);
  p.contact_conductance = contact.number("conductance", "W/(m2 K)", conductance_range, 0.0);
  p.thermal_contact_distance = contact.number("thermal_contact_distance", "m",
                                              Range::non_negative(), 0.5 * particle_spacing);
  const std::string update =
      contact.choice("thermal_update", {"exponential", "explicit"}, "exponential");
  p.thermal_update =
      update == "explicit" ? ThermalUpdate::explicit_rate : ThermalUpdate::exponential;
  p.contact_length = particle_spacing;
  p.specific_heat = specific_heat;
  validate(p);
  return p;
}

}  // namespace cosim::contact
