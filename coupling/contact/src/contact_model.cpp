// The contact step's kernels: one forall over the particles that finds each particle's contact,
// applies the penalty, friction and thermal laws, and adds the pair's interface terms.
#include "cosim/contact/contact_model.hpp"

#include <algorithm>
#include <string>

#include "cosim/contact/mechanical_contact.hpp"
#include "cosim/contact/thermal_contact.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/forall_lanes.hpp"
#include "cosim/core/primitives.hpp"

namespace cosim::contact {

namespace {

const ContactParameters& checked(const ContactParameters& parameters) {
  validate(parameters);
  return parameters;
}

}  // namespace

CuttingForces cutting_forces(const ContactForces& forces, const double cutting_direction[2]) {
  const Vec2 e_c{cutting_direction[0], cutting_direction[1]};
  const Vec2 e = (1.0 / norm(e_c)) * e_c;
  const Vec2 e_p{-e.y, e.x};
  // The force on the tool is minus the sum of the forces on the particles.
  const Vec2 on_tool{-(forces.normal_x + forces.friction_x),
                     -(forces.normal_y + forces.friction_y)};
  return {-dot(on_tool, e), dot(on_tool, e_p)};
}

ContactModel::ContactModel(const Backend& backend, const coupling::InterfaceDefinition& definition,
                           const ContactParameters& parameters)
    : backend_(backend),
      parameters_(checked(parameters)),
      boundary_(backend, definition),
      grid_(boundary_, std::max(parameters.thermal_contact_distance, parameters.contact_length)) {}

void ContactModel::find_contacts(const double* x, const double* y, std::size_t n,
                                 const ToolMotion& tool, ContactPoint* out) const {
  const ToolBoundaryView boundary = boundary_.view();
  const SegmentGridView grid = grid_.view();
  const double px = tool.position[0], py = tool.position[1];
  const double thermal_distance = parameters_.thermal_contact_distance;
  forall(backend_, n, [=] COSIM_LAMBDA(std::size_t i) {
    out[i] = find_contact(boundary, grid, Vec2{x[i] - px, y[i] - py}, thermal_distance);
  });
  backend_.synchronize();
}

namespace {

// Everything the per-particle contact body reads, by value (a kernel argument).
struct StepInputs {
  ToolBoundaryView boundary;
  SegmentGridView grid;
  InterfaceAccumulatorView interface;
  PairRecordsView records;  // set: the pairs are recorded per slot (the ordered sum), no atomics
  bool accumulate, thermal, exponential;
  ContactParticles q;
  Vec2 tool_position, tool_velocity;
  double dt, kappa, mu, eta, beta, hc, contact_length, cp, thermal_distance;
  const double* node_temperature;
};

// The contact of particles list[k] (list null: k itself), k < n, with `lanes` GPU threads per
// particle sharing the narrow phase (the CPU: one). The laws and the writes: the group's leader.
// The pair's interface terms: recorded in slot k (in.records set) or added with atomics.
// (A free function: nvcc does not take extended lambdas in functions whose address is not
// taken.)
void contact_pass(const Backend& backend, const StepInputs in, const std::uint32_t* list,
                  std::size_t n, unsigned lanes) {
  forall_lanes(backend, n, lanes, [=] COSIM_LAMBDA(std::size_t k, Lanes group) {
    const ContactParticles& q = in.q;
    const ToolBoundaryView& boundary = in.boundary;
    const std::size_t i = list ? std::size_t(list[k]) : k;
    const Vec2 position{q.x[i], q.y[i]};
    const ContactPoint c =
        find_contact(boundary, in.grid, position - in.tool_position, in.thermal_distance, group);
    if (!group.leader()) return;
    const double dt = in.dt;
    Vec2 normal_force, friction;
    double heat_rate = 0;
    // This pair's interface terms and the segments they go to (-1: none).
    double pair[interface_term_count];
    std::int32_t thermal_segment = -1, contact_segment = -1;
    // Far from the tool (nearly every particle) nothing more than the position is read.
    const double mass = c.segment >= 0 ? q.mass[i] : 0.0;
    if (c.segment >= 0 && c.inside) {
      normal_force = penalty_force(in.kappa, mass, c.penetration(), dt, c.normal);
      const Vec2 relative_velocity = Vec2{q.velocity_x[i], q.velocity_y[i]} - in.tool_velocity;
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
      friction_heat_terms(pair, tool_share > 0 ? tool_share * power * dt : 0.0, c.weight_b);
    }
    if (in.thermal && c.thermal_segment >= 0) {
      const std::size_t s = std::size_t(c.thermal_segment);
      // The exponential update's effective conductance is the exact heat of the particle's own
      // relaxation over the step; a held particle does not relax, so it conducts hc l_p.
      const bool held = q.flags && (q.flags[i] & q.held_temperature_flag) != 0;
      const double conductance =
          in.exponential && !held ? effective_conductance(in.hc, in.contact_length, dt, mass, in.cp)
                                  : in.hc * in.contact_length;
      const double temperature = q.temperature[i];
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
  });
}

// After a near-list build: what the step would write for a particle outside the grid (no
// contact: zero forces, heat and history; no contact point), written once for every particle the
// list leaves out. Between builds they stay outside the grid, so these stay what a step over all
// particles would write.
void clear_unlisted(const Backend& backend, const ContactParticles q, const std::uint32_t* listed) {
  forall(backend, q.count, [=] COSIM_LAMBDA(std::size_t i) {
    if (listed[i]) return;
    q.contact_force_x[i] = 0.0;
    q.contact_force_y[i] = 0.0;
    q.friction_force_x[i] = 0.0;
    q.friction_force_y[i] = 0.0;
    q.contact_heat_rate[i] = 0.0;
    if (q.contact_points) q.contact_points[i] = ContactPoint{};
  });
}

// The step's inputs, checked.
StepInputs step_inputs(const ContactModel& model, const ContactParticles& particles,
                       const ToolMotion& tool, double dt, const double* tool_node_temperature,
                       InterfaceAccumulator* accumulator) {
  if (!(dt > 0)) throw InternalError("contact step: dt must be positive");
  const ContactParameters& p = model.parameters();
  const bool thermal = p.contact_conductance > 0;
  if (thermal && (!tool_node_temperature || !particles.temperature))
    throw InternalError(
        "contact step: conduction on (hc > 0) needs particle and tool temperatures");
  if ((particles.add_force_x == nullptr) != (particles.add_force_y == nullptr))
    throw InternalError("contact step: give both added-force arrays or neither");
  if (accumulator && accumulator->segment_count() != model.boundary().segment_count())
    throw InternalError("contact step: the accumulator's segment count differs from the tool's");
  StepInputs in;
  in.boundary = model.boundary().view();
  in.grid = model.grid().view();
  in.accumulate = accumulator != nullptr;
  in.interface = in.accumulate ? accumulator->view() : InterfaceAccumulatorView{};
  in.thermal = thermal;
  in.exponential = p.thermal_update == ThermalUpdate::exponential;
  in.q = particles;
  in.tool_position = Vec2{tool.position[0], tool.position[1]};
  in.tool_velocity = Vec2{tool.velocity[0], tool.velocity[1]};
  in.dt = dt;
  in.kappa = p.penalty_stiffness;
  in.mu = p.friction_coefficient;
  in.eta = p.friction_heat_fraction;
  in.beta = p.friction_heat_to_tool;
  in.hc = p.contact_conductance;
  in.contact_length = p.contact_length;
  in.cp = p.specific_heat;
  in.thermal_distance = p.thermal_contact_distance;
  in.node_temperature = tool_node_temperature;
  return in;
}

}  // namespace

void ContactModel::step(const ContactParticles& particles, const ToolMotion& tool, double dt,
                        const double* tool_node_temperature,
                        InterfaceAccumulator* accumulator) const {
  const StepInputs in = step_inputs(*this, particles, tool, dt, tool_node_temperature, accumulator);
  contact_pass(backend_, in, nullptr, particles.count, 1);
  if (accumulator) accumulator->add_time(dt);
}

void ContactModel::step(const ContactParticles& particles, const ToolMotion& tool, double dt,
                        const double* tool_node_temperature, InterfaceAccumulator* accumulator,
                        NearList& near, const ParticleMotionBound& bound) const {
  StepInputs in = step_inputs(*this, particles, tool, dt, tool_node_temperature, accumulator);
  if (!near.holds(particles.count, bound, in.tool_position)) {
    near.rebuild(in.grid, particles.x, particles.y, particles.count, bound, in.tool_position);
    clear_unlisted(backend_, particles, near.flags_.data());
  }
  near.steps_ += 1;
  const bool ordered = accumulator && accumulator->summation() == InterfaceSummation::ordered;
  if (ordered) in.records = near.pair_records();
  contact_pass(backend_, in, near.indices(), near.size(), near_list_lanes_);
  if (ordered) accumulator->add_ordered(in.records, near.size());
  if (accumulator) accumulator->add_time(dt);
}

void ContactModel::set_near_list_lanes(unsigned lanes) {
  if (!is_lane_count(lanes))
    throw InputError("contact: near-list lanes must be a power of two from 1 to 32, got " +
                     std::to_string(lanes));
  near_list_lanes_ = lanes;
}

ContactForces ContactModel::sum_forces(const ContactParticles& particles) const {
  ContactForces f;
  f.normal_x = reduce_sum(backend_, particles.contact_force_x, particles.count);
  f.normal_y = reduce_sum(backend_, particles.contact_force_y, particles.count);
  f.friction_x = reduce_sum(backend_, particles.friction_force_x, particles.count);
  f.friction_y = reduce_sum(backend_, particles.friction_force_y, particles.count);
  return f;
}

}  // namespace cosim::contact
