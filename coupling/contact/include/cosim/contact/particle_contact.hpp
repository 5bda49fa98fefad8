// The contact of one particle with the tool (narrow phase, penalty, friction, thermal pair, its
// interface terms and its outputs), host/device: the one body behind ContactModel's contact pass
// and the SPH solver's loop contact (LoopContact: in its position loop or beside its force
// loop), so they cannot drift apart.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/contact/contact_query.hpp"
#include "cosim/contact/interface_accumulator.hpp"
#include "cosim/contact/mechanical_contact.hpp"
#include "cosim/contact/segment_grid.hpp"
#include "cosim/contact/thermal_contact.hpp"
#include "cosim/contact/tool_boundary.hpp"
#include "cosim/core/forall_lanes.hpp"
#include "cosim/core/host_device.hpp"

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
  // at a temperature) where flags[i] & fixed_temperature_flag. Such a particle's capacity is in
  // effect infinite, so it takes the full conductance hc l_p under either thermal update.
  const std::uint8_t* flags = nullptr;
  std::uint8_t fixed_temperature_flag = 0;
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

// Everything the per-particle contact reads, by value (a kernel argument).
struct ContactStepInputs {
  ToolBoundaryView boundary;
  SegmentGridView grid;
  InterfaceAccumulatorView interface;
  PairRecordsView records;  // set: the pairs are recorded per slot (the ordered sum), no atomics
  bool accumulate = false, thermal = false, exponential = false;
  ContactParticles q;
  Vec2 tool_position, tool_velocity;
  double dt = 0, kappa = 0, mu = 0, eta = 0, beta = 0, hc = 0, contact_length = 0, cp = 0,
         thermal_distance = 0;
  const double* node_temperature = nullptr;
};

// A particle's state read from the ContactParticles arrays, each field only when the contact
// needs it (far from the tool nothing but the position is read).
struct ParticleFromArrays {
  const ContactParticles* q;
  std::size_t i;
  COSIM_HD Vec2 position() const { return Vec2{q->x[i], q->y[i]}; }
  COSIM_HD Vec2 velocity() const { return Vec2{q->velocity_x[i], q->velocity_y[i]}; }
  COSIM_HD double mass() const { return q->mass[i]; }
  COSIM_HD double temperature() const { return q->temperature[i]; }
};

// A particle's state a solver already holds in registers (its position loop), converted to
// double: the same values the arrays would give after the loop writes them.
struct ParticleFromValues {
  double x, y, velocity_x, velocity_y, particle_mass, particle_temperature;
  COSIM_HD Vec2 position() const { return Vec2{x, y}; }
  COSIM_HD Vec2 velocity() const { return Vec2{velocity_x, velocity_y}; }
  COSIM_HD double mass() const { return particle_mass; }
  COSIM_HD double temperature() const { return particle_temperature; }
};

// The contact of particle i (slot k of the near list; k = i without one) with `group` GPU threads
// sharing the narrow phase (the CPU: one). The laws and the writes: the group's leader. The
// pair's interface terms: recorded in slot k (in.records set) or added with atomics. Inlined:
// a call that is not passes `in` by address, and nvcc then copies the kernel argument to every
// thread's stack (docs/sph.md: this made the SPH loop that calls it 3x slower).
template <class Particle>
COSIM_HD inline void particle_contact(const ContactStepInputs& in, std::size_t k, std::size_t i,
                                      const Particle& particle, const Lanes& group) {
  const ContactParticles& q = in.q;
  const ToolBoundaryView& boundary = in.boundary;
  const ContactPoint c = find_contact(boundary, in.grid, particle.position() - in.tool_position,
                                      in.thermal_distance, group);
  if (!group.leader()) return;
  const double dt = in.dt;
  Vec2 normal_force, friction;
  double heat_rate = 0;
  // This pair's interface terms and the segments they go to (-1: none).
  double pair[interface_term_count];
  std::int32_t thermal_segment = -1, contact_segment = -1;
  // Far from the tool (nearly every particle) nothing more than the position is read.
  const double mass = c.segment >= 0 ? particle.mass() : 0.0;
  if (c.segment >= 0 && c.inside) {
    normal_force = penalty_force(in.kappa, mass, c.penetration(), dt, c.normal);
    const Vec2 relative_velocity = particle.velocity() - in.tool_velocity;
    const Vec2 sliding = tangential_part(relative_velocity, c.normal);
    friction = coulomb_friction(Vec2{q.friction_force_x[i], q.friction_force_y[i]}, sliding,
                                c.normal, mass, dt, in.mu, norm(normal_force))
                   .force;
    const double power = friction_power(in.eta, friction, sliding);
    // The tool takes its share only on segments the FEM side treats as contact boundary;
    // elsewhere all the friction heat stays in the particle (none is lost).
    const double tool_share = boundary.may_contact[c.segment] ? in.beta : 0.0;
    heat_rate += (1.0 - tool_share) * power;
    contact_segment = c.segment;
    force_terms(pair, normal_force, friction, dt);
    friction_heat_terms(pair, power * dt, tool_share > 0 ? tool_share * power * dt : 0.0,
                        c.weight_b);
  }
  if (in.thermal && c.thermal_segment >= 0) {
    const std::size_t s = std::size_t(c.thermal_segment);
    // The exponential update's effective conductance is the exact heat of the particle's own
    // relaxation over the step; a held particle does not relax, so it conducts hc l_p.
    const bool held = q.flags && (q.flags[i] & q.fixed_temperature_flag) != 0;
    const double conductance =
        in.exponential && !held ? effective_conductance(in.hc, in.contact_length, dt, mass, in.cp)
                                : in.hc * in.contact_length;
    const double temperature = particle.temperature();
    const double heat_out = contact_heat_rate(conductance, temperature, c.thermal_weight_b,
                                              in.node_temperature[boundary.node_a(s)],
                                              in.node_temperature[boundary.node_b(s)]);
    heat_rate -= heat_out;
    thermal_segment = c.thermal_segment;
    conduction_terms(pair, conductance * dt, c.thermal_weight_b, temperature, heat_out * dt);
  }
  if (in.records.values)
    in.records.store(k, pair, thermal_segment, contact_segment);
  else if (in.accumulate)
    in.interface.add_pair(pair, thermal_segment, contact_segment);
  q.contact_force_x[i] = normal_force.x;
  q.contact_force_y[i] = normal_force.y;
  q.friction_force_x[i] = friction.x;
  q.friction_force_y[i] = friction.y;
  q.contact_heat_rate[i] = heat_rate;
  if (q.add_force_x && (c.segment >= 0 || c.thermal_segment >= 0)) {
    q.add_force_x[i] += normal_force.x + friction.x;
    q.add_force_y[i] += normal_force.y + friction.y;
    if (q.add_heat) q.add_heat[i] += heat_rate;
  }
  if (q.contact_points) q.contact_points[i] = c;
}

// The contact as a solver's own loop evaluates it (SolverContact::plan_loop_step): the step's
// inputs and the near list both ways: particle -> slot (listed[i] != 0: particle i is in slot
// slot[i]) and slot -> particle (indices[k], k < size), with the lanes per listed particle.
// active false: no contact this step. sums (host only): the accumulator whose ordered sums may
// still read the pair records this step rewrites; whoever runs the contact orders it after them
// first (sums->join() on the stream it runs on, or join_into a side stream). loads_final (set by
// the plan's caller; false unless it says so): the caller's finish will not change the loads the
// contact adds, so a solver may use them in the contact's own pass instead of after finish.
struct LoopContact {
  bool active = false;
  const std::uint32_t* listed = nullptr;
  const std::uint32_t* slot = nullptr;
  const std::uint32_t* indices = nullptr;
  std::size_t size = 0;
  unsigned lanes = 1;
  ContactStepInputs inputs;
  const InterfaceAccumulator* sums = nullptr;
  bool loads_final = false;
};

}  // namespace cosim::contact
