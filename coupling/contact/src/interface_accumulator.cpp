// The window's interface data from the per-segment time integrals the contact kernels summed.
#include "cosim/contact/interface_accumulator.hpp"

namespace cosim::contact {

InterfaceAccumulator::InterfaceAccumulator(const Backend& backend, std::size_t segment_count)
    : segment_count_(segment_count), terms_(backend, interface_term_count * segment_count) {
  reset();
}

void InterfaceAccumulator::reset() {
  terms_.set_zero();
  accumulated_time_ = 0;
}

coupling::WorkpieceToTool InterfaceAccumulator::finish_window(std::uint64_t window_index,
                                                              double start_time,
                                                              const double tool_position[2]) {
  const std::vector<double> host = terms_.to_host();
  const std::size_t n = segment_count_;
  const double length = accumulated_time_;
  const double per_second = length > 0 ? 1.0 / length : 0.0;
  auto average = [&](InterfaceTerm k) {
    std::vector<double> out(n);
    for (std::size_t s = 0; s < n; ++s) out[s] = host[k * n + s] * per_second;
    return out;
  };
  coupling::WorkpieceToTool message;
  message.window_index = window_index;
  message.start_time = start_time;
  message.length = length;
  message.tool_position[0] = tool_position[0];
  message.tool_position[1] = tool_position[1];
  message.conductance_aa = average(term_conductance_aa);
  message.conductance_ab = average(term_conductance_ab);
  message.conductance_bb = average(term_conductance_bb);
  message.weighted_temperature_a = average(term_weighted_temperature_a);
  message.weighted_temperature_b = average(term_weighted_temperature_b);
  message.friction_heat_a = average(term_friction_heat_a);
  message.friction_heat_b = average(term_friction_heat_b);
  double heat_out = 0, friction = 0;
  for (std::size_t s = 0; s < n; ++s) {
    heat_out += host[term_heat_out * n + s];
    friction += host[term_friction_heat_a * n + s] + host[term_friction_heat_b * n + s];
  }
  ContactForces forces;
  for (std::size_t s = 0; s < n; ++s) {
    forces.normal_x += host[term_normal_force_x * n + s] * per_second;
    forces.normal_y += host[term_normal_force_y * n + s] * per_second;
    forces.friction_x += host[term_friction_force_x * n + s] * per_second;
    forces.friction_y += host[term_friction_force_y * n + s] * per_second;
  }
  window_forces_ = forces;
  message.heat_out_of_workpiece = heat_out;
  message.friction_heat_to_tool = friction;
  reset();
  return message;
}

}  // namespace cosim::contact
