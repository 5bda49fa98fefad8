// Test harness: an elastic Ti6Al4V block of SPH particles (the real solver) under the flat
// underside of a rigid tool (the real contact library through the solver's external-load hook),
// loaded by a traction on its far (bottom) side and, after it has settled, dragged along the tool
// by a uniform body force ramped up over a given time.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::contact::test {

struct BlockOnToolSpec {
  double dx = 5e-6;             // [m]
  int columns = 20, rows = 10;  // particles
  double pressure = 50e6;       // [Pa] traction on the bottom row, pushing the block up
  double friction_coefficient = 0.35;
  double drag_start = 6e-7;   // [s] the drag starts (the block has settled under the load)
  double drag_ramp = 1e-7;    // [s] from 0 to the full drag
  double drag = 0;            // [N/m] full drag along +x (a body force, spread by mass)
  double damping_rate = 5e7;  // [1/s] c of the damping force -c m v (dynamic relaxation); once
                              //   the drag starts, -c m (v_x - v_cm,x) along x (the block's
                              //   motion along the tool is left free)
  bool near_list = false;     // the contact over its near list, with the solver's motion bound
  bool loop_contact = false;  // the contact inside the solver's position loop (over its near
                              //   list; Solver::set_loop_contact) instead of the load hook
};

// What the run records every step, after the contact step of that step.
struct BlockSample {
  double time = 0;        // [s] (positions' time)
  double reaction_y = 0;  // [N/m] contact force on the block, y (the tool pushes down: < 0)
  double normal_y = 0;    // [N/m] the penalty part of it
  double friction_x = 0;  // [N/m] friction on the block along x
  double velocity_x = 0;  // [m/s] the block's mass-averaged velocity along x (half step)
  double velocity_y = 0;
};

class BlockOnTool {
 public:
  BlockOnTool(const Backend& backend, const BlockOnToolSpec& spec);

  // Steps until time() >= t, recording one sample per step.
  void run_until(double t);
  void run_steps(int steps);

  const BlockOnToolSpec& spec() const { return spec_; }
  double load() const;        // [N/m] the traction's total, pressure x width
  double total_mass() const;  // [kg/m]
  const std::vector<BlockSample>& samples() const { return samples_; }
  sph::Solver<double>& solver() { return *solver_; }
  const SolverContact<double>& contact() const { return *contact_; }
  double drag_at(double time) const;  // [N/m] the drag at a time

 private:
  BlockOnToolSpec spec_;
  Backend backend_;
  std::unique_ptr<sph::Solver<double>> solver_;
  std::unique_ptr<ContactModel> model_;
  std::unique_ptr<SolverContact<double>> contact_;
  DeviceArray<double> momentum_x_, momentum_y_;  // m v per particle, for the reductions
  std::vector<BlockSample> samples_;
  // The loop contact's step, from plan to finish.
  sph::ExternalLoads<double> planned_loads_;
  double planned_time_ = 0;
  // Records the step's sample (after its contact) and adds the block's own loads.
  void sample_and_load(const sph::ParticleView<double>& p, const sph::ExternalLoads<double>& loads,
                       double time);
};

}  // namespace cosim::contact::test
