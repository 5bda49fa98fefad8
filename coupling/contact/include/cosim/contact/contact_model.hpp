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
#include "cosim/contact/segment_grid.hpp"
#include "cosim/contact/tool_boundary.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/coupling/interface_data.hpp"

namespace cosim::contact {

// The particles, as pointers into the SPH side's arrays (backend memory), workpiece frame.
struct ContactParticles {
  std::size_t count = 0;
  const double* x = nullptr;  // [m]
  const double* y = nullptr;
  const double* velocity_x = nullptr;  // [m/s]
  const double* velocity_y = nullptr;
  const double* mass = nullptr;         // [kg/m] per unit depth
  const double* temperature = nullptr;  // [K]; may be null when the conductance is 0
  // In, optional (null: none held): particle i's temperature is held (a reservoir, a region held
  // at a temperature) where flags[i] & held_temperature_flag. Such a particle's capacity is in
  // effect infinite, so it takes the full conductance hc l_p under either thermal update.
  const std::uint8_t* flags = nullptr;
  std::uint8_t held_temperature_flag = 0;
  // In: last step's friction force (the trial force's history); out: this step's [N/m].
  double* friction_force_x = nullptr;
  double* friction_force_y = nullptr;
  // Out: the penalty force [N/m] and the heat into the particle from the contact [W/m]
  // (-conduction + (1 - beta_fri) friction power).
  double* contact_force_x = nullptr;
  double* contact_force_y = nullptr;
  double* contact_heat_rate = nullptr;
  // Out, optional (null: not used): load arrays the step adds to, for particles with a contact
  // only: penalty + friction force [N/m] and the contact heat rate [W/m] (a solver's own loads,
  // so no second pass adds them; add_heat may be null). Particles far from the tool: untouched.
  double* add_force_x = nullptr;
  double* add_force_y = nullptr;
  double* add_heat = nullptr;
  // Out, optional (null: not written): the contact point of each particle.
  ContactPoint* contact_points = nullptr;
};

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
