// The workpiece side's contact with the tool (contact_driver.hpp): installing it on the solver.
#include "contact_driver.hpp"

#include <spdlog/spdlog.h>

#include "loop_contact.hpp"

namespace cosim::sph::coupled {

void install_contact(Solver<double>& solver, ContactDriver& driver) {
  const std::size_t history_x = solver.add_particle_array();
  const std::size_t history_y = solver.add_particle_array();
  const std::size_t particles = solver.particle_count();
  const bool beside = particles >= contact_beside_force_loop_from;
  spdlog::info("contact pass: {} ({} particles, {} {})",
               beside ? "beside the force loop" : "in the position loop", particles,
               beside ? ">=" : "<", contact_beside_force_loop_from);
  Solver<double>::LoopContactHook in_loop = loop_contact_hook(
      [&driver, &solver, history_x, history_y](
          const ParticleView<double>& p, const ExternalLoads<double>& l, double t, double dt) {
        take_returned_heat(solver, driver);
        return driver.plan(p, l, t, dt, solver.particle_array(history_x),
                           solver.particle_array(history_y), motion_bound(solver));
      });
  in_loop.placement = beside ? Solver<double>::LoopContactPlacement::beside_force_loop
                             : Solver<double>::LoopContactPlacement::in_position_loop;
  in_loop.finish = [&driver, &solver] {
    driver.finish([&solver] { return solver.bounded_heat(); }, solver.temperature_range());
  };
  in_loop.save = [&driver] { driver.save(); };
  in_loop.restore = [&driver] { driver.restore(); };
  solver.set_loop_contact(std::move(in_loop));
}

void take_returned_heat(Solver<double>& solver, ContactDriver& driver) {
  if (driver.return_spread) driver.taken(solver.take_bounded_heat());
}

double mean_contact_temperature(const coupling::InterfaceDefinition& d,
                                const std::vector<double>& temperature) {
  std::vector<char> on(d.node_count(), 0);
  for (std::size_t s = 0; s < d.segment_count(); ++s)
    if (d.segment_may_contact[s]) on[d.segment_nodes[2 * s]] = on[d.segment_nodes[2 * s + 1]] = 1;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < on.size(); ++i)
    if (on[i]) sum += temperature[i], ++n;
  return n ? sum / double(n) : 0.0;
}

}  // namespace cosim::sph::coupled
