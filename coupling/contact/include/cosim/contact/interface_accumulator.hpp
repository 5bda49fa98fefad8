// Sums, per tool boundary segment and over a coupling window, what the particles in contact put
// on the segment's two nodes (the Robin terms H, F and the friction load G of the FEM side), with
// atomics from the contact kernels, and hands the window's average over as a WorkpieceToTool.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cosim/contact/atomic_add.hpp"
#include "cosim/contact/contact_forces.hpp"
#include "cosim/contact/segment_geometry.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/host_device.hpp"
#include "cosim/coupling/interface_data.hpp"

namespace cosim::contact {

// The time integrals kept per segment (each an array of segment_count doubles).
enum InterfaceTerm : std::size_t {
  term_conductance_aa,          // int G phi_a phi_a dt  [J/(m K)]
  term_conductance_ab,          // int G phi_a phi_b dt
  term_conductance_bb,          // int G phi_b phi_b dt
  term_weighted_temperature_a,  // int G phi_a T_p dt    [J/m]
  term_weighted_temperature_b,  // int G phi_b T_p dt
  term_friction_heat_a,         // int beta Q_fri phi_a dt [J/m]
  term_friction_heat_b,         // int beta Q_fri phi_b dt
  term_heat_out,                // int Q_cond dt as the particles computed it [J/m]
  term_normal_force_x,          // int f_cont dt on the particles at this segment [N s/m]
  term_normal_force_y,
  term_friction_force_x,  // int f_fri dt
  term_friction_force_y,
  interface_term_count
};

struct InterfaceAccumulatorView {
  std::size_t segment_count = 0;
  double* terms = nullptr;  // term k of segment s at terms[k * segment_count + s]

  COSIM_HD double* term(std::size_t k, std::size_t s) const {
    return terms + k * segment_count + s;
  }

  // One particle-segment pair over dt: conductance G [W/(m K)], weight phi_b, particle
  // temperature T_p [K], the heat the particle lost, heat_out = Q_cond dt [J/m].
  COSIM_HD void add_conduction(std::size_t s, double conductance_dt, double weight_b,
                               double particle_temperature, double heat_out) const {
    const double wa = 1.0 - weight_b, wb = weight_b;
    atomic_add(term(term_conductance_aa, s), conductance_dt * wa * wa);
    atomic_add(term(term_conductance_ab, s), conductance_dt * wa * wb);
    atomic_add(term(term_conductance_bb, s), conductance_dt * wb * wb);
    atomic_add(term(term_weighted_temperature_a, s), conductance_dt * wa * particle_temperature);
    atomic_add(term(term_weighted_temperature_b, s), conductance_dt * wb * particle_temperature);
    atomic_add(term(term_heat_out, s), heat_out);
  }
  // A penetrating particle's penalty and friction forces over dt [N s/m], on its segment.
  COSIM_HD void add_forces(std::size_t s, Vec2 normal_force, Vec2 friction, double dt) const {
    atomic_add(term(term_normal_force_x, s), normal_force.x * dt);
    atomic_add(term(term_normal_force_y, s), normal_force.y * dt);
    atomic_add(term(term_friction_force_x, s), friction.x * dt);
    atomic_add(term(term_friction_force_y, s), friction.y * dt);
  }
  // The tool's share of a pair's friction heat over dt, heat = beta Q_fri dt [J/m].
  COSIM_HD void add_friction_heat(std::size_t s, double heat, double weight_b) const {
    atomic_add(term(term_friction_heat_a, s), heat * (1.0 - weight_b));
    atomic_add(term(term_friction_heat_b, s), heat * weight_b);
  }
};

class InterfaceAccumulator {
 public:
  InterfaceAccumulator(const Backend& backend, std::size_t segment_count);

  InterfaceAccumulatorView view() { return {segment_count_, terms_.data()}; }
  std::size_t segment_count() const noexcept { return segment_count_; }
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
  // The raw time integrals (host copy), term-major like the view.
  std::vector<double> integrals() const { return terms_.to_host(); }
  void reset();

 private:
  std::size_t segment_count_;
  DeviceArray<double> terms_;
  double accumulated_time_ = 0;
  ContactForces window_forces_;
};

}  // namespace cosim::contact
