// The contact step's kernels: one forall over the particles that finds each particle's contact,
// applies the penalty, friction and thermal laws, and adds the pair's interface terms.
#include "cosim/contact/contact_model.hpp"

#include <algorithm>
#include <string>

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

// The contact of particles list[k] (list null: k itself), k < n, with `lanes` GPU threads per
// particle sharing the narrow phase (the CPU: one): particle_contact for each. (A free function:
// nvcc does not take extended lambdas in functions whose address is not taken.)
void contact_pass(const Backend& backend, const ContactStepInputs in, const std::uint32_t* list,
                  std::size_t n, unsigned lanes) {
  forall_lanes(backend, n, lanes, [=] COSIM_LAMBDA(std::size_t k, Lanes group) {
    const std::size_t i = list ? std::size_t(list[k]) : k;
    particle_contact(in, k, i, ParticleFromArrays{&in.q, i}, group);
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
ContactStepInputs step_inputs(const ContactModel& model, const ContactParticles& particles,
                              const ToolMotion& tool, double dt,
                              const double* tool_node_temperature,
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
  ContactStepInputs in;
  in.boundary = model.boundary().view();
  in.grid = model.grid().view();
  in.accumulate = accumulator != nullptr;
  // Unjoined: the caller orders the contact after the running ordered sums (LoopContact::sums).
  in.interface = in.accumulate ? accumulator->view_unjoined() : InterfaceAccumulatorView{};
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
  const ContactStepInputs in =
      step_inputs(*this, particles, tool, dt, tool_node_temperature, accumulator);
  if (accumulator) accumulator->join();
  contact_pass(backend_, in, nullptr, particles.count, 1);
  if (accumulator) accumulator->add_time(dt);
}

void ContactModel::step(const ContactParticles& particles, const ToolMotion& tool, double dt,
                        const double* tool_node_temperature, InterfaceAccumulator* accumulator,
                        NearList& near, const ParticleMotionBound& bound) const {
  const LoopContact plan =
      plan_loop_step(particles, tool, dt, tool_node_temperature, accumulator, near, bound);
  if (plan.sums) plan.sums->join();
  contact_pass(backend_, plan.inputs, near.indices(), near.size(), near_list_lanes_);
  finish_loop_step(plan, accumulator, near);
}

LoopContact ContactModel::plan_loop_step(const ContactParticles& particles, const ToolMotion& tool,
                                         double dt, const double* tool_node_temperature,
                                         InterfaceAccumulator* accumulator, NearList& near,
                                         const ParticleMotionBound& bound) const {
  // The last step's ordered sum may still be reading the pair records this step rewrites: the
  // caller joins plan.sums on the stream the contact runs on (no wait here, so that a contact on
  // a side stream does not hold up the main one).
  LoopContact plan;
  plan.sums = accumulator;
  plan.inputs = step_inputs(*this, particles, tool, dt, tool_node_temperature, accumulator);
  if (!near.holds(particles.count, bound, plan.inputs.tool_position)) {
    near.rebuild(plan.inputs.grid, particles.x, particles.y, particles.count, bound,
                 plan.inputs.tool_position);
    clear_unlisted(backend_, particles, near.flags_.data());
  }
  near.steps_ += 1;
  near.listed_sum_ += std::int64_t(near.size());
  if (accumulator && accumulator->summation() == InterfaceSummation::ordered)
    plan.inputs.records = near.pair_records();
  plan.active = near.size() > 0;
  plan.listed = near.flags_.data();
  plan.slot = near.offsets_.data();
  plan.indices = near.indices();
  plan.size = near.size();
  plan.lanes = near_list_lanes_;
  return plan;
}

void ContactModel::finish_loop_step(const LoopContact& contact, InterfaceAccumulator* accumulator,
                                    const NearList& near) const {
  if (!accumulator) return;
  if (contact.inputs.records.values) accumulator->add_ordered(contact.inputs.records, near.size());
  accumulator->add_time(contact.inputs.dt);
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
