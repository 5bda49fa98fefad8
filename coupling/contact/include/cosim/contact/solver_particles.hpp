// The contact step for a particle solver that keeps its particles in its own order and precision
// (the SPH solver: float or double, reordered at every neighbour build): its fields read in place
// (double) or converted (float), the friction history kept by particle id so that it survives the
// reordering, and the contact loads added to the solver's own load arrays.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/contact/contact_model.hpp"
#include "cosim/core/device_array.hpp"

namespace cosim::contact {

// The solver's particles: device pointers (backend memory), `count` particles in the solver's
// current order; id[i] in [0, id_count) follows a particle through reorderings.
template <class Real>
struct SolverParticles {
  std::size_t count = 0;
  const std::uint32_t* id = nullptr;
  const Real *x = nullptr, *y = nullptr;                    // [m] workpiece frame
  const Real *velocity_x = nullptr, *velocity_y = nullptr;  // [m/s]
  const Real* mass = nullptr;                               // [kg/m]
  const Real* temperature = nullptr;                        // [K]; may be null when hc = 0
  // Optional: temperature held where flags[i] & fixed_temperature_flag (ContactParticles).
  const std::uint8_t* flags = nullptr;
  std::uint8_t fixed_temperature_flag = 0;
  // Optional, double only: the friction history [N/m] in the solver's current order, which the
  // solver itself carries through its reorderings (a per-particle array of the solver, zeroed at
  // the start), read and written in place. Null: SolverContact keeps the history by particle id and
  // gathers / scatters it around every step (two more passes over all particles).
  Real *friction_history_x = nullptr, *friction_history_y = nullptr;
  // Optional: what the solver guarantees about its order and motion (the solver's adapter gives
  // it). Given (displacement >= 0), the step visits only a near list that it rebuilds when the
  // epoch changes or the travel may have used up its margin; not given, every particle every step.
  ParticleMotionBound motion_bound;
};

// The solver's per-particle load arrays (device pointers): the contact adds to them.
template <class Real>
struct SolverLoads {
  Real *force_x = nullptr, *force_y = nullptr;  // [N/m]
  Real* heat = nullptr;  // [W/m]; may be null when hc = 0 and no friction heat is wanted
};

template <class Real>
class SolverContact {
 public:
  // id_count: one more than the largest particle id (the solver's initial particle count).
  SolverContact(const ContactModel& model, std::size_t id_count);

  // Gathers each particle's friction history by id (or uses the caller's, in its order, when
  // particles.friction_history_x is set), converts the fields when Real is not double, runs
  // ContactModel::step, keeps the new friction forces (by id, or in the caller's arrays) and adds
  // penalty + friction force and contact heat to `loads` (only particles with a contact get
  // any; in double the step adds them itself, so double with the history in order is one pass
  // over the particles). The model must outlive this object.
  void step(const SolverParticles<Real>& particles, const SolverLoads<Real>& loads,
            const ToolMotion& tool, double dt, const double* tool_node_temperature,
            InterfaceAccumulator* accumulator);

  // The step split for a solver that runs the contact inside its own position loop
  // (a solver's own loops): double, the friction history in the solver's order and a
  // motion bound only (InternalError otherwise). plan_loop_step takes the particles at the step's
  // start (it may rebuild the near list from them) and gives what the loop passes to
  // particle_contact for each listed particle, with the values at the step's end;
  // finish_loop_step, after the loop, adds the recorded pairs and the step's time. The same
  // results as step() on the particles at the step's end.
  LoopContact plan_loop_step(const SolverParticles<Real>& particles, const SolverLoads<Real>& loads,
                             const ToolMotion& tool, double dt, const double* tool_node_temperature,
                             InterfaceAccumulator* accumulator);
  void finish_loop_step(InterfaceAccumulator* accumulator);

  // The forces of the last step summed over the particles [N/m] (reductions: for output times).
  ContactForces last_forces() const;
  // The particles as the last step's ContactModel::step saw them, less the load arrays it added
  // to (in double the solver's own arrays: valid until the solver's next step).
  ContactParticles last_particles() const { return view_; }
  // The near list the steps with a motion bound use (its builds and steps: the rebuild share).
  const NearList& near_list() const noexcept { return near_; }
  NearList& near_list() noexcept { return near_; }

 private:
  const ContactModel& model_;
  std::size_t id_count_;
  DeviceArray<double> x_, y_, velocity_x_, velocity_y_, mass_, temperature_;
  DeviceArray<double> friction_x_, friction_y_, force_x_, force_y_, heat_;
  DeviceArray<double> history_x_, history_y_;  // the friction force by particle id [N/m]
  ContactParticles view_;
  NearList near_;
  LoopContact plan_;  // the last plan_loop_step's

  // Points v's per-particle outputs at this object's arrays and keeps v as last_particles().
  void keep_view_with_outputs(ContactParticles& v);
};

extern template class SolverContact<float>;
extern template class SolverContact<double>;

}  // namespace cosim::contact
