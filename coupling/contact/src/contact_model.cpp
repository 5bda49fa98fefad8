// The contact step's kernels: one forall over the particles that finds each particle's contact,
// applies the penalty, friction and thermal laws, and adds the pair's interface terms.
#include "cosim/contact/contact_model.hpp"

#include <algorithm>

#include "cosim/contact/mechanical_contact.hpp"
#include "cosim/contact/thermal_contact.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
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

void ContactModel::step(const ContactParticles& particles, const ToolMotion& tool, double dt,
                        const double* tool_node_temperature,
                        InterfaceAccumulator* accumulator) const {
  if (!(dt > 0)) throw InternalError("contact step: dt must be positive");
  const ContactParameters& p = parameters_;
  const bool thermal = p.contact_conductance > 0;
  if (thermal && (!tool_node_temperature || !particles.temperature))
    throw InternalError(
        "contact step: conduction on (hc > 0) needs particle and tool temperatures");
  if ((particles.add_force_x == nullptr) != (particles.add_force_y == nullptr))
    throw InternalError("contact step: give both added-force arrays or neither");
  if (accumulator && accumulator->segment_count() != boundary_.segment_count())
    throw InternalError("contact step: the accumulator's segment count differs from the tool's");

  const ToolBoundaryView boundary = boundary_.view();
  const SegmentGridView grid = grid_.view();
  const bool accumulate = accumulator != nullptr;
  const InterfaceAccumulatorView interface =
      accumulate ? accumulator->view() : InterfaceAccumulatorView{};
  const ContactParticles q = particles;
  const Vec2 tool_position{tool.position[0], tool.position[1]};
  const Vec2 tool_velocity{tool.velocity[0], tool.velocity[1]};
  const double kappa = p.penalty_stiffness, mu = p.friction_coefficient;
  const double eta = p.friction_heat_fraction, beta = p.friction_heat_to_tool;
  const double hc = p.contact_conductance, contact_length = p.contact_length;
  const double cp = p.specific_heat, thermal_distance = p.thermal_contact_distance;
  const bool exponential = p.thermal_update == ThermalUpdate::exponential;
  const double* node_temperature = tool_node_temperature;

  forall(backend_, q.count, [=] COSIM_LAMBDA(std::size_t i) {
    const Vec2 position{q.x[i], q.y[i]};
    const ContactPoint c = find_contact(boundary, grid, position - tool_position, thermal_distance);
    Vec2 normal_force, friction;
    double heat_rate = 0;
    // Far from the tool (nearly every particle) nothing more than the position is read.
    const double mass = c.segment >= 0 ? q.mass[i] : 0.0;
    if (c.segment >= 0 && c.inside) {
      normal_force = penalty_force(kappa, mass, c.penetration(), dt, c.normal);
      const Vec2 relative_velocity = Vec2{q.velocity_x[i], q.velocity_y[i]} - tool_velocity;
      const Vec2 sliding = tangential_part(relative_velocity, c.normal);
      friction = coulomb_friction(Vec2{q.friction_force_x[i], q.friction_force_y[i]}, sliding,
                                  c.normal, mass, dt, mu, norm(normal_force))
                     .force;
      const double power = friction_power(eta, friction, sliding);
      // The tool takes its share only on segments the FEM side treats as contact boundary;
      // elsewhere all the friction heat stays in the particle (none is lost).
      const double tool_share = boundary.may_contact[c.segment] ? beta : 0.0;
      heat_rate += (1.0 - tool_share) * power;
      if (accumulate) interface.add_forces(std::size_t(c.segment), normal_force, friction, dt);
      if (accumulate && tool_share > 0)
        interface.add_friction_heat(std::size_t(c.segment), tool_share * power * dt, c.weight_b);
    }
    if (thermal && c.thermal_segment >= 0) {
      const std::size_t s = std::size_t(c.thermal_segment);
      // The exponential update's effective conductance is the exact heat of the particle's own
      // relaxation over the step; a held particle does not relax, so it conducts hc l_p.
      const bool held = q.flags && (q.flags[i] & q.held_temperature_flag) != 0;
      const double conductance = exponential && !held
                                     ? effective_conductance(hc, contact_length, dt, mass, cp)
                                     : hc * contact_length;
      const double temperature = q.temperature[i];
      const double heat_out = contact_heat_rate(conductance, temperature, c.thermal_weight_b,
                                                node_temperature[boundary.node_a(s)],
                                                node_temperature[boundary.node_b(s)]);
      heat_rate -= heat_out;
      if (accumulate)
        interface.add_conduction(s, conductance * dt, c.thermal_weight_b, temperature,
                                 heat_out * dt);
    }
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
  if (accumulator) accumulator->add_time(dt);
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
