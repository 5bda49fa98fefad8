// Range checks of the contact parameters and their reading from a scene's [contact] table.
#include "cosim/contact/contact_parameters.hpp"

#include <cmath>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/coupling_keys.hpp"

namespace cosim::contact {

namespace {

void check(const char* name, double value, Range range, const char* unit) {
  if (!std::isfinite(value) || !range.contains(value))
    throw InputError(std::string("contact parameter ") + name + " = " + with_unit(value, unit) +
                     " is outside " + range.describe());
}

}  // namespace

void validate(const ContactParameters& p) {
  namespace k = keys::contact;
  check("penalty_stiffness", p.penalty_stiffness, k::penalty_stiffness.range, "[-]");
  check("friction_coefficient", p.friction_coefficient, k::friction_coefficient.range, "[-]");
  check("friction_heat_fraction", p.friction_heat_fraction, k::friction_heat_fraction.range, "[-]");
  check("friction_heat_to_tool", p.friction_heat_to_tool, k::friction_heat_to_tool.range, "[-]");
  check("conductance", p.contact_conductance, k::conductance.range, "W/(m2 K)");
  check("contact_length", p.contact_length, Range::positive(), "m");
  check("thermal_contact_distance", p.thermal_contact_distance, k::thermal_contact_distance.range,
        "m");
  check("specific_heat", p.specific_heat, Range::positive(), "J/(kg K)");
}

ContactParameters read_contact_parameters(const SceneSection& contact, double particle_spacing,
                                          double specific_heat) {
  namespace k = keys::contact;
  ContactParameters p;
  p.penalty_stiffness = contact.number(k::penalty_stiffness);
  p.friction_coefficient = contact.number(k::friction_coefficient);
  p.friction_heat_fraction = contact.number(k::friction_heat_fraction);
  p.friction_heat_to_tool = contact.number(k::friction_heat_to_tool);
  p.contact_conductance = contact.number(k::conductance);
  p.thermal_contact_distance = contact.number(k::thermal_contact_distance, 0.5 * particle_spacing);
  p.thermal_update = contact.choice(k::thermal_update) == "explicit" ? ThermalUpdate::explicit_rate
                                                                     : ThermalUpdate::exponential;
  p.contact_length = particle_spacing;
  p.specific_heat = specific_heat;
  validate(p);
  return p;
}

}  // namespace cosim::contact
