// The window's interface data from the per-segment time integrals the contact kernels summed,
// and the ordered per-segment sum of a near-list step's pair records.
#include "cosim/contact/interface_accumulator.hpp"

#include "cosim/core/forall_lanes.hpp"

namespace cosim::contact {

namespace {

// Lanes per segment in the ordered sum: a warp strides over the listed particles.
constexpr unsigned ordered_sum_lanes = 32;

// One group per segment: each lane adds the slots rank, rank + size, ... in order (lane 0 from the
// segment's running total, so that one lane, the CPU, adds exactly as serial atomics would), then
// the group's butterfly sum. Each segment has one writer: no atomics. (A free function: nvcc
// does not take extended lambdas in functions whose address is not taken.)
void sum_pairs_by_segment(const Backend& backend, InterfaceAccumulatorView out,
                          PairRecordsView records, std::size_t count) {
  forall_lanes(backend, out.segment_count, ordered_sum_lanes,
               [=] COSIM_LAMBDA(std::size_t s, Lanes group) {
                 double sum[interface_term_count];
                 for (std::size_t t = 0; t < interface_term_count; ++t)
                   sum[t] = group.leader() ? *out.term(t, s) : 0.0;
                 const std::int32_t segment = std::int32_t(s);
                 // Slots rank, rank + size, ... in order, read `chunk` at a time so that their
                 // loads are in flight together (the same order as a plain strided loop).
                 constexpr unsigned chunk = 4;
                 for (std::size_t base = 0; base < count; base += chunk * group.size) {
                   std::int32_t thermal[chunk], contact[chunk];
                   for (unsigned u = 0; u < chunk; ++u) {
                     const std::size_t k = base + u * group.size + group.rank;
                     thermal[u] = k < count ? records.thermal_segment[k] : -1;
                     contact[u] = k < count ? records.contact_segment[k] : -1;
                   }
                   for (unsigned u = 0; u < chunk; ++u) {
                     if (thermal[u] != segment && contact[u] != segment) continue;
                     const std::size_t k = base + u * group.size + group.rank;
                     for (std::size_t t = 0; t < interface_term_count; ++t)
                       if (is_thermal_term(t) ? thermal[u] == segment : contact[u] == segment)
                         sum[t] += records.values[t * records.capacity + k];
                   }
                 }
                 for (std::size_t t = 0; t < interface_term_count; ++t) sum[t] = group.sum(sum[t]);
                 if (group.leader())
                   for (std::size_t t = 0; t < interface_term_count; ++t) *out.term(t, s) = sum[t];
               });
}

}  // namespace

InterfaceAccumulator::InterfaceAccumulator(const Backend& backend, std::size_t segment_count,
                                           InterfaceSummation summation)
    : backend_(backend),
      segment_count_(segment_count),
      summation_(summation),
      terms_(backend, interface_term_count * segment_count),
      side_(std::make_unique<StreamFork>(backend)) {
  reset();
}

void InterfaceAccumulator::add_ordered(const PairRecordsView& records, std::size_t count) {
  if (count == 0) return;
  side_->fork();
  sum_pairs_by_segment(side_->side(), InterfaceAccumulatorView{segment_count_, terms_.data()},
                       records, count);
}

void InterfaceAccumulator::reset() {
  join();
  terms_.set_zero();
  accumulated_time_ = 0;
}

coupling::WorkpieceToTool InterfaceAccumulator::finish_window(std::uint64_t window_index,
                                                              double start_time,
                                                              const double tool_position[2]) {
  join();
  const std::vector<double> host = terms_.to_host();
  const std::size_t n = segment_count_;
  const double length = accumulated_time_;
  const double per_second = length > 0 ? 1.0 / length : 0.0;
  auto average = [&](std::size_t k) {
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
  // The window's terms come first in the accumulator's order (InterfaceTerm).
  for (std::size_t k = 0; k < coupling::segment_term_count; ++k)
    message.*coupling::segment_term_fields[k] = average(k);
  double heat_out = 0, friction = 0, friction_made = 0;
  for (std::size_t s = 0; s < n; ++s) {
    heat_out += host[term_heat_out * n + s];
    friction += host[term_friction_heat_a * n + s] + host[term_friction_heat_b * n + s];
    friction_made += host[term_friction_heat * n + s];
  }
  window_friction_heat_ = friction_made;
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
