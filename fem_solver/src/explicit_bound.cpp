// The forward-Euler time step checked at the door against the bound with full contact.
#include "cosim/fem/explicit_bound.hpp"

#include <cmath>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/fem/thermal_solver.hpp"

namespace cosim::fem {

double explicit_bound_at_full_contact(const ToolModel& model) {
  const FemConfig& config = model.config;
  coupling::WorkpieceToTool contact = prescribed_interface_data(model);
  if (config.contact_conductance > 0)
    for (const auto& name : config.contact_groups)
      add_prescribed_contact(model.mesh, model.interface, model.mesh.require_group(name),
                             config.contact_conductance, 0.0, 0.0, contact);
  TimeOptions options = config.time;
  options.scheme = TimeScheme::forward_euler;
  options.mass = MassMatrix::lumped;
  options.time_step = 0;  // the bound is asked for, not a step
  ThermalSolver solver(Backend::cpu(), model.mesh, model.system, model.interface, options,
                       config.initial_temperature);
  solver.set_interface_data(contact);
  return solver.explicit_stability_bound();
}

double check_explicit_time_step(const ToolModel& model) {
  const FemConfig& config = model.config;
  if (config.time.scheme != TimeScheme::forward_euler) return INFINITY;
  const double bound = explicit_bound_at_full_contact(model);
  const double dt = config.time.time_step;
  if (dt > bound) {
    std::string contact =
        config.contact_conductance > 0
            ? " with the contact groups in full contact at contact.conductance = " +
                  with_unit(config.contact_conductance, "W/(m2 K)")
            : "";
    if (!config.prescribed_contact.empty()) contact += " with the prescribed contact";
    throw InputError(config.where + ": fem.time_step = " + with_unit(dt, "s") +
                     " is above the forward-Euler stability bound " + with_unit(bound, "s") +
                     " of this mesh" + contact +
                     " (the most heat exchange a window can bring): choose fem.time_step <= " +
                     with_unit(bound, "s") +
                     " or an implicit fem.scheme (\"backward_euler\", \"crank_nicolson\")");
  }
  return bound;
}

}  // namespace cosim::fem
