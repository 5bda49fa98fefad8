// The contact step on the SPH side: for every particle, the broad and narrow phase against the
// moving tool, the penalty and friction forces, the contact heat rate, and the pair's terms added
// to the window's interface data. One source for the CPU and CUDA backends.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "cosim/contact/contact_forces.hpp"
#include "cosim/contact/contact_parameters.hpp"
#include "cosim/contact/contact_query.hpp"
#include "cosim/contact/interface_accumulator.hpp"
#include "cosim/contact/near_list.hpp"
#include "cosim/contact/particle_contact.hpp"
#include "cosim/contact/segment_grid.hpp"
#include "cosim/contact/tool_boundary.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/coupling/interface_data.hpp"

namespace cosim::contact {

struct ToolMotion {
  double position[2] = {0, 0};  // [m] tool-frame origin in the workpiece frame
  double velocity[2] = {0, 0};  // [m/s]
};

// GPU threads sharing one near particle's narrow phase, by default: a cell lists a handful of
// segments and a row band a few more, so 8 lanes do them in one or two rounds, 4 particles per
// warp (ContactModel::set_near_list_lanes to tune it on a card).
inline constexpr unsigned default_near_list_lanes = 8;

class ContactModel {
 public:
  // Checks the parameters and the boundary (cosim::InputError) and builds the broad phase.
  ContactModel(const Backend& backend, const coupling::InterfaceDefinition& definition,
               const ContactParameters& parameters);

  // One step of length dt [s]. tool_node_temperature: [K] per boundary node (backend memory),
  // held fixed over the step; may be null when the conductance is 0. accumulator: may be null.
  // Every particle is visited (one thread each on the GPU); the outputs are written for all.
  void step(const ContactParticles& particles, const ToolMotion& tool, double dt,
            const double* tool_node_temperature, InterfaceAccumulator* accumulator) const;

  // The same step, the same results, visiting only the particles of `near` (rebuilt first unless
  // it still holds every particle that can be inside the grid, given `bound`), with
  // near_list_lanes() GPU threads per particle in the narrow phase. The outputs of the particles
  // it leaves out are written (zero) at its builds only: between builds the caller must not
  // change them (the friction history included), which the bound's epoch guarantees for a
  // solver that reorders its arrays.
  void step(const ContactParticles& particles, const ToolMotion& tool, double dt,
            const double* tool_node_temperature, InterfaceAccumulator* accumulator, NearList& near,
            const ParticleMotionBound& bound) const;

  // The near-list step split for a caller that runs particle_contact inside its own loop over
  // every particle (the SPH position loop, with particle i at the positions the step ends at):
  // plan_loop_step rebuilds `near` unless it holds (as step() does, from the positions in
  // `particles` now: the step's start, within the bound's epoch) and gives the step's inputs;
  // after the loop, finish_loop_step adds the recorded pairs (ordered sums) and the step's
  // time. The same results as step() when the loop gives particle_contact the values step()
  // would read. Before the contact runs, the caller joins the plan's `sums` (the accumulator's
  // ordered sums still reading the pair records) on the stream the contact runs on.
  LoopContact plan_loop_step(const ContactParticles& particles, const ToolMotion& tool, double dt,
                             const double* tool_node_temperature, InterfaceAccumulator* accumulator,
                             NearList& near, const ParticleMotionBound& bound) const;
  void finish_loop_step(const LoopContact& contact, InterfaceAccumulator* accumulator,
                        const NearList& near) const;

  // Contact points only (geometry): for n points (x, y) in the workpiece frame.
  void find_contacts(const double* x, const double* y, std::size_t n, const ToolMotion& tool,
                     ContactPoint* out) const;

  // The forces of the last step, summed over the particles (four reduce_sum calls on the
  // backend: for output times; the accumulator gives the window's average without them).
  ContactForces sum_forces(const ContactParticles& particles) const;

  const ToolBoundary& boundary() const noexcept { return boundary_; }
  const SegmentGrid& grid() const noexcept { return grid_; }
  const ContactParameters& parameters() const noexcept { return parameters_; }
  const Backend& backend() const noexcept { return backend_; }
  unsigned near_list_lanes() const noexcept { return near_list_lanes_; }
  // A power of two, 1 to 32 (cosim::InputError otherwise); the results do not depend on it.
  void set_near_list_lanes(unsigned lanes);

 private:
  Backend backend_;
  ContactParameters parameters_;
  ToolBoundary boundary_;
  SegmentGrid grid_;
  unsigned near_list_lanes_ = default_near_list_lanes;
};

}  // namespace cosim::contact
