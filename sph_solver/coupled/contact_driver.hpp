// The workpiece side's contact with the tool between exchanges: the contact step every SPH step
// (in the solver's loops), the window's interface data, and the heat the tool did
// not book given back to the particles (the conservative scheme, docs/coupling.md).
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "contact_loads.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/interface_accumulator.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/sph/particles.hpp"
#include "cosim/sph/solver.hpp"
#include "coupled_config.hpp"
#include "sph_contact_adapter.hpp"

namespace cosim::sph::coupled {

// The workpiece side's state of the contact between exchanges, driven from the solver's loop
// contact (install_contact): the contact step through SolverContact (loads
// added to the solver's arrays, the friction history in the solver's own partner arrays), the
// window's interface data, and the return of the energy defect.
struct ContactDriver {
  const Backend& backend;
  contact::SolverContact<double> contact;
  contact::InterfaceAccumulator accumulator;
  coupling::InterfaceDefinition definition;
  DeviceArray<double> tool_temperature;  // per boundary node [K], as last received
  DeviceArray<double> weight;            // per particle, for spreading the returned heat
  // Heat [J/m] the tool did not book of what the particles gave (the scheme's defect), to be
  // given back to the particles in contact at the next step; and what was given back so far.
  // It goes in as the solver's bounded heat (Solver::bounded_heat: no particle is taken beyond
  // the maximum principle's range); what the bounds hold back waits for the next step.
  double pending_return = 0, returned = 0;
  bool return_spread = false;  // shares handed to the solver, not yet taken (taken())
  bool closing = false;        // the last step: only the pending heat, no contact
  double specific_heat = 0;    // [J/(kg K)] the particles' (the contact law's)

  ContactDriver(const Backend& b, const contact::ContactModel& m,
                const coupling::InterfaceDefinition& d, std::size_t particles)
      : backend(b),
        contact(m, particles),
        accumulator(b, d.segment_count()),
        definition(d),
        tool_temperature(b, d.node_count()),
        weight(b, particles),
        specific_heat(m.parameters().specific_heat) {
    set_tool_temperature(std::vector<double>(d.node_count(), d.initial_temperature));
  }

  void set_tool_temperature(const std::vector<double>& t) { tool_temperature.copy_from_host(t); }

  // The heat the particles took of the last shares [J/m] (Solver::take_bounded_heat), booked as
  // given back; the rest stays pending.
  void taken(double heat) {
    return_spread = false;
    // Every share taken whole (equal up to round-off): all given, none left to carry.
    const bool whole = std::abs(pending_return - heat) <= 1e-12 * std::abs(pending_return);
    returned += whole ? pending_return : heat;
    pending_return = whole ? 0.0 : pending_return - heat;
  }

  contact::ToolMotion motion(double time) const {
    contact::ToolMotion m;
    for (int k = 0; k < 2; ++k) {
      m.position[k] = definition.initial_position[k] + definition.velocity[k] * time;
      m.velocity[k] = definition.velocity[k];
    }
    return m;
  }

  // The contact runs in the solver's loops (Solver::set_loop_contact, inside the position loop
  // or beside the force loop): plan before it, finish once it is done. The solver's loads are
  // zero before, so at finish they hold exactly the contact's forces and heat rates (on the
  // listed particles only, which is all after_contact changes: its weights are |heat|).
  // history_x, history_y: the friction history in the solver's current order (its partner
  // arrays, which it reorders with the particles and restores on a failure replay). bound: the
  // solver's (motion_bound, sph_contact_adapter.hpp), so the contact steps over its near list.
  contact::LoopContact plan(const ParticleView<double>& p, const ExternalLoads<double>& loads,
                            double time, double dt, double* history_x, double* history_y,
                            const contact::ParticleMotionBound& bound) {
    const contact::SolverParticles<double> particles = particles_of(p, history_x, history_y, bound);
    step_accumulator = closing ? nullptr : &accumulator;
    step_view = p;
    step_loads = loads;
    step_count = p.count;
    contact::LoopContact planned = contact.plan_loop_step(
        particles, contact::SolverLoads<double>{loads.force_x, loads.force_y, loads.heat},
        motion(time), dt, tool_temperature.data(), step_accumulator);
    // after_contact changes the loads only on a closing step or with heat to give back (once a
    // window in a conservative run): on every other step they are final at the contact.
    planned.loads_final = !closing && pending_return == 0;
    return planned;
  }

  // bounded_heat: the solver's (Solver::bounded_heat), asked for only when heat is to be spread;
  // range: the solver's, which its bounded heat keeps the particles in.
  template <class BoundedHeat>
  void finish(BoundedHeat&& bounded_heat, const TemperatureRange& range) {
    contact.finish_loop_step(step_accumulator);
    after_contact(step_loads, step_count, bounded_heat, range);
  }

  // The heat still to give back and the heat given back, kept with the solver's last good state
  // (LoopContactHook::save, restore) so that a replay gives back what the first pass gave. The
  // window's interface sums are not: a replay ends the run.
  void save() { saved = {pending_return, returned, return_spread}; }
  void restore() {
    pending_return = saved.pending_return;
    returned = saved.returned;
    return_spread = saved.return_spread;
  }

 private:
  static contact::SolverParticles<double> particles_of(const ParticleView<double>& p,
                                                       double* history_x, double* history_y,
                                                       const contact::ParticleMotionBound& bound) {
    contact::SolverParticles<double> particles = contact_particles(p, fixed_temperature_flag);
    particles.friction_history_x = history_x;
    particles.friction_history_y = history_y;
    particles.motion_bound = bound;
    return particles;
  }

  // After the contact of a step: a closing step's loads dropped, the pending heat handed to the
  // solver: in a window, as shares of the particles' contact heat rates (the pairs that carried
  // it); on the closing step, the last chance, in proportion to each particle's room within the
  // range, so that all of it fits wherever the whole body has room.
  template <class BoundedHeat>
  void after_contact(const ExternalLoads<double>& loads, std::size_t count,
                     BoundedHeat&& bounded_heat, const TemperatureRange& range) {
    if (pending_return == 0 && !closing) return;
    double sum = 0;
    if (closing) {
      // Loads of a step that is not part of any window: none.
      fill_zero(backend, count, loads.force_x);
      fill_zero(backend, count, loads.force_y);
      fill_zero(backend, count, loads.heat);
      if (pending_return != 0 && step_view.temperature)
        sum = room_weights(backend, count, step_view.temperature, step_view.mass, step_view.flags,
                           fixed_temperature_flag, specific_heat, range.floor(), range.ceiling(),
                           pending_return > 0, weight.data());
    } else {
      sum = contact_weights(backend, count, loads.heat, weight.data());
    }
    if (sum > 0 && pending_return != 0) {
      spread_by_weight(backend, count, weight.data(), sum, pending_return, bounded_heat());
      return_spread = true;
    }
  }

  // The planned step's, for finish().
  contact::InterfaceAccumulator* step_accumulator = nullptr;
  ParticleView<double> step_view;
  ExternalLoads<double> step_loads;
  std::size_t step_count = 0;
  struct {
    double pending_return = 0, returned = 0;
    bool return_spread = false;
  } saved;  // save()'s
};

// From this many particles up the contact runs beside the force loop on a side stream, below it
// inside the position loop: the faster of the two on the H100 at 150k and at 4k particles (the
// same results either way: docs/contact.md).
inline constexpr std::size_t contact_beside_force_loop_from = 50000;

// Sets the driver's contact on the solver, in the place its particle count picks, with the
// friction history in two of the solver's particle arrays; logs the place and why.
void install_contact(Solver<double>& solver, ContactDriver& driver);

// Books what the particles took of the heat the driver last spread (after the step that added
// it: before a window's defect is worked out, and at the next step's plan).
void take_returned_heat(Solver<double>& solver, ContactDriver& driver);

// The mean of the tool temperatures [K] over the nodes of segments that may contact.
double mean_contact_temperature(const coupling::InterfaceDefinition& d,
                                const std::vector<double>& temperature);

}  // namespace cosim::sph::coupled
