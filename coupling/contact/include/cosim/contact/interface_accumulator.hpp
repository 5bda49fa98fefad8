// Sums, per tool boundary segment and over a coupling window, what the particles in contact put
// on the segment's two nodes (the Robin terms H, F and the friction load G of the FEM side), and
// hands the window's average over as a WorkpieceToTool. Two ways to sum: atomics from the
// contact kernel (any order), or, for the near-list step, each pair's terms recorded per listed
// particle and summed per segment in a fixed order (bitwise reproducible run to run).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "cosim/contact/atomic_add.hpp"
#include "cosim/contact/contact_forces.hpp"
#include "cosim/contact/segment_geometry.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/host_device.hpp"
#include "cosim/core/stream_fork.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/coupling/interface_terms.hpp"

namespace cosim::contact {

// The time integrals kept per segment (each an array of segment_count doubles): first the
// window's seven terms in coupling::SegmentTerm's order (cosim/coupling/interface_terms.hpp),
// integrated over time (int G phi_a phi_a dt [J/(m K)], int G phi_a T_p dt [J/m], int beta Q_fri
// phi_a dt [J/m], ...: the window's message holds them over its length), then the rest.
using coupling::term_contact_matrix_aa;
using coupling::term_contact_matrix_ab;
using coupling::term_contact_matrix_bb;
using coupling::term_friction_heat_a;
using coupling::term_friction_heat_b;
using coupling::term_weighted_temperature_a;
using coupling::term_weighted_temperature_b;
enum InterfaceTerm : std::size_t {
  term_heat_out = coupling::segment_term_count,  // int Q_cond dt as the particles computed it [J/m]
  term_normal_force_x,  // int f_cont dt on the particles at this segment [N s/m]
  term_normal_force_y,
  term_friction_force_x,  // int f_fri dt
  term_friction_force_y,
  term_friction_heat,  // int eta |f_fri . v_s| dt, both shares [J/m]
  interface_term_count
};

// Which segment a term belongs to: the pair's thermal segment (conduction) or its contact segment
// (forces, friction heat).
COSIM_HD inline bool is_thermal_term(std::size_t k) {
  return k <= term_weighted_temperature_b || k == term_heat_out;
}

// A pair's terms over dt, by InterfaceTerm (one source for the atomic and the ordered sums).
// Conduction: conductance G [W/(m K)] times dt, weight phi_b, particle temperature T_p [K], the
// heat the particle lost, heat_out = Q_cond dt [J/m].
COSIM_HD inline void conduction_terms(double* term, double conductance_dt, double weight_b,
                                      double particle_temperature, double heat_out) {
  const double wa = 1.0 - weight_b, wb = weight_b;
  term[term_contact_matrix_aa] = conductance_dt * wa * wa;
  term[term_contact_matrix_ab] = conductance_dt * wa * wb;
  term[term_contact_matrix_bb] = conductance_dt * wb * wb;
  term[term_weighted_temperature_a] = conductance_dt * wa * particle_temperature;
  term[term_weighted_temperature_b] = conductance_dt * wb * particle_temperature;
  term[term_heat_out] = heat_out;
}
// A penetrating particle's penalty and friction forces over dt [N s/m].
COSIM_HD inline void force_terms(double* term, Vec2 normal_force, Vec2 friction, double dt) {
  term[term_normal_force_x] = normal_force.x * dt;
  term[term_normal_force_y] = normal_force.y * dt;
  term[term_friction_force_x] = friction.x * dt;
  term[term_friction_force_y] = friction.y * dt;
}
// A pair's friction heat over dt, Q_fri dt [J/m], and the tool's share of it, beta Q_fri dt, on
// the segment's two nodes.
COSIM_HD inline void friction_heat_terms(double* term, double heat, double tool_heat,
                                         double weight_b) {
  term[term_friction_heat] = heat;
  term[term_friction_heat_a] = tool_heat * (1.0 - weight_b);
  term[term_friction_heat_b] = tool_heat * weight_b;
}

// This step's pair terms of each listed particle (slot k of the near list), for the ordered sum:
// values[t * capacity + k] for term t; the thermal and contact segments (-1: none).
struct PairRecordsView {
  std::size_t capacity = 0;
  double* values = nullptr;
  std::int32_t* thermal_segment = nullptr;
  std::int32_t* contact_segment = nullptr;

  COSIM_HD void store(std::size_t k, const double* term, std::int32_t thermal,
                      std::int32_t contact) const {
    thermal_segment[k] = thermal;
    contact_segment[k] = contact;
    for (std::size_t t = 0; t < interface_term_count; ++t) {
      const bool used = is_thermal_term(t) ? thermal >= 0 : contact >= 0;
      values[t * capacity + k] = used ? term[t] : 0.0;
    }
  }
};

// How the accumulator sums the pairs of a near-list step: `ordered` (per segment, in the list's
// order: bitwise reproducible run to run; one more pass over the segments per step) or `atomic`
// (atomics from the contact kernel, in any order). The step over every particle always uses
// atomics.
enum class InterfaceSummation { ordered, atomic };

struct InterfaceAccumulatorView {
  std::size_t segment_count = 0;
  double* terms = nullptr;  // term k of segment s at terms[k * segment_count + s]

  COSIM_HD double* term(std::size_t k, std::size_t s) const {
    return terms + k * segment_count + s;
  }

  // One particle-segment pair over dt: conductance G [W/(m K)], weight phi_b, particle
  // temperature T_p [K], the heat the particle lost, heat_out = Q_cond dt [J/m].
  // A pair's terms (conduction_terms and the others), added with atomics: the thermal terms on
  // segment `thermal`, the others on `contact` (-1: none).
  COSIM_HD void add_pair(const double* pair, std::int32_t thermal, std::int32_t contact) const {
    for (std::size_t t = 0; t < interface_term_count; ++t) {
      const std::int32_t s = is_thermal_term(t) ? thermal : contact;
      if (s >= 0) atomic_add(term(t, std::size_t(s)), pair[t]);
    }
  }
};

class InterfaceAccumulator {
 public:
  InterfaceAccumulator(const Backend& backend, std::size_t segment_count,
                       InterfaceSummation summation = InterfaceSummation::ordered);

  // The terms for kernels that add to them on the backend (after any ordered sum still running).
  InterfaceAccumulatorView view() {
    join();
    return {segment_count_, terms_.data()};
  }
  // The same terms without the join: for a contact step that orders itself after the running
  // ordered sums on the stream it runs on (LoopContact::sums, join or join_into).
  InterfaceAccumulatorView view_unjoined() { return {segment_count_, terms_.data()}; }
  std::size_t segment_count() const noexcept { return segment_count_; }
  InterfaceSummation summation() const noexcept { return summation_; }
  // Adds the pairs recorded for slots [0, count) to every segment's terms, in slot order on each
  // segment (a group of GPU lanes per segment; fixed lane assignment and tree: reproducible).
  // On CUDA the sum runs on a side stream after the work queued so far, so the backend's next
  // kernels (the SPH's force loop) do not wait for it; join() before the records are written
  // again (the contact's next step does) and every use of the terms here joins.
  void add_ordered(const PairRecordsView& records, std::size_t count);
  // The backend's work queued from now on waits for the ordered sums queued so far (no host
  // wait; nothing to do on the CPU or when none is running).
  void join() const { side_->join(); }
  // The same for the work queued on `waiter` from now on (a side stream that runs the contact).
  void join_into(const Backend& waiter) const { side_->join_into(waiter); }
  // The time summed so far in this window [s] (the contact steps add their dt).
  double accumulated_time() const noexcept { return accumulated_time_; }
  void add_time(double dt) { accumulated_time_ += dt; }

  // The window's message: every term divided by the accumulated time (so the FEM side, applying
  // them over the window's length, gets back the same heat), heat_out_of_workpiece and
  // friction_heat_to_tool as totals [J/m]; then starts the next window from zero.
  coupling::WorkpieceToTool finish_window(std::uint64_t window_index, double start_time,
                                          const double tool_position[2]);
  // The contact forces on the particles averaged over the window that finish_window closed last
  // (summed over segments; the same as averaging sum_forces over the window's steps).
  const ContactForces& window_forces() const noexcept { return window_forces_; }
  // The friction heat made in that window, both bodies' shares [J/m].
  double window_friction_heat() const noexcept { return window_friction_heat_; }
  // The raw time integrals (host copy), term-major like the view.
  std::vector<double> integrals() const {
    join();
    return terms_.to_host();
  }
  void reset();

 private:
  Backend backend_;
  std::size_t segment_count_;
  InterfaceSummation summation_;
  DeviceArray<double> terms_;
  std::unique_ptr<StreamFork> side_;  // the ordered sums' stream (after terms_: gone before it)
  double accumulated_time_ = 0;
  ContactForces window_forces_;
  double window_friction_heat_ = 0;
};

}  // namespace cosim::contact
