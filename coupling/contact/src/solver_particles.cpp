// SolverContact: gather a solver's particles into double arrays (friction history by id), run the
// contact step, scatter the history back by id and add the loads, one forall each way.
#include "cosim/contact/solver_particles.hpp"

#include <string>
#include <type_traits>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"

namespace cosim::contact {

namespace {

// Free functions: nvcc refuses extended lambdas inside constructors and member templates' bodies
// whose address cannot be taken.
// Where the converted fields go (the SolverContact's own arrays; only for Real != double).
struct Converted {
  double *x, *y, *velocity_x, *velocity_y, *mass, *temperature;
};

template <class Real>
void convert(const Backend& backend, SolverParticles<Real> in, Converted out) {
  forall(backend, in.count, [=] COSIM_LAMBDA(std::size_t i) {
    out.x[i] = double(in.x[i]);
    out.y[i] = double(in.y[i]);
    out.velocity_x[i] = double(in.velocity_x[i]);
    out.velocity_y[i] = double(in.velocity_y[i]);
    out.mass[i] = double(in.mass[i]);
    if (in.temperature) out.temperature[i] = double(in.temperature[i]);
  });
}

// Each particle's friction history, by id, into the solver's current order.
void gather_history(const Backend& backend, std::size_t count, const std::uint32_t* ids,
                    const double* history_x, const double* history_y, double* friction_x,
                    double* friction_y) {
  forall(backend, count, [=] COSIM_LAMBDA(std::size_t i) {
    const std::uint32_t id = ids[i];
    friction_x[i] = history_x[id];
    friction_y[i] = history_y[id];
  });
}

// The new history back by id (history_x null: the caller's in-order history was written in
// place by the step), and the loads added unless the step added them (add_loads false). A
// particle outside the broad-phase grid got nothing from the contact step (all its outputs are
// zero), so only its history is written (zero); the rest is read and written only near the tool.
template <class Real>
void scatter(const Backend& backend, std::size_t count, const std::uint32_t* ids,
             ContactParticles in, SegmentGridView grid, Vec2 tool_position, SolverLoads<Real> loads,
             bool add_loads, double* history_x, double* history_y) {
  forall(backend, count, [=] COSIM_LAMBDA(std::size_t i) {
    std::uint32_t cx = 0, cy = 0;
    if (!grid.cell_of(Vec2{in.x[i], in.y[i]} - tool_position, cx, cy)) {
      if (history_x) {
        history_x[ids[i]] = 0.0;
        history_y[ids[i]] = 0.0;
      }
      return;
    }
    if (history_x) {
      history_x[ids[i]] = in.friction_force_x[i];
      history_y[ids[i]] = in.friction_force_y[i];
    }
    if (!add_loads) return;
    loads.force_x[i] += Real(in.contact_force_x[i] + in.friction_force_x[i]);
    loads.force_y[i] += Real(in.contact_force_y[i] + in.friction_force_y[i]);
    if (loads.heat) loads.heat[i] += Real(in.contact_heat_rate[i]);
  });
}

void check_particle_count(std::size_t count, std::size_t id_count) {
  if (count > id_count)
    throw InternalError("contact: " + std::to_string(count) + " particles, more than the " +
                        std::to_string(id_count) + " ids the contact was set up for");
}

// A double solver's fields as the contact reads them: in place.
ContactParticles fields_in_place(const SolverParticles<double>& particles) {
  ContactParticles v;
  v.count = particles.count;
  v.x = particles.x;
  v.y = particles.y;
  v.velocity_x = particles.velocity_x;
  v.velocity_y = particles.velocity_y;
  v.mass = particles.mass;
  v.temperature = particles.temperature;
  v.flags = particles.flags;
  v.fixed_temperature_flag = particles.fixed_temperature_flag;
  return v;
}

}  // namespace

template <class Real>
SolverContact<Real>::SolverContact(const ContactModel& model, std::size_t id_count)
    : model_(model), id_count_(id_count), near_(model.backend(), model.grid().view().cell_size) {
  const Backend& b = model.backend();
  std::vector<DeviceArray<double>*> arrays{&friction_x_, &friction_y_, &force_x_,  &force_y_,
                                           &heat_,       &history_x_,  &history_y_};
  if constexpr (!std::is_same_v<Real, double>)
    arrays.insert(arrays.end(), {&x_, &y_, &velocity_x_, &velocity_y_, &mass_, &temperature_});
  for (DeviceArray<double>* a : arrays) *a = DeviceArray<double>(b, id_count);
  history_x_.set_zero();
  history_y_.set_zero();
}

template <class Real>
void SolverContact<Real>::step(const SolverParticles<Real>& particles,
                               const SolverLoads<Real>& loads, const ToolMotion& tool, double dt,
                               const double* tool_node_temperature,
                               InterfaceAccumulator* accumulator) {
  check_particle_count(particles.count, id_count_);
  ContactParticles v;
  const Backend& b = model_.backend();
  if constexpr (std::is_same_v<Real, double>) {
    v = fields_in_place(particles);  // double: the contact reads the solver's arrays in place
  } else {
    v.count = particles.count;
    v.flags = particles.flags;
    v.fixed_temperature_flag = particles.fixed_temperature_flag;
    convert(b, particles,
            Converted{x_.data(), y_.data(), velocity_x_.data(), velocity_y_.data(), mass_.data(),
                      temperature_.data()});
    v.x = x_.data();
    v.y = y_.data();
    v.velocity_x = velocity_x_.data();
    v.velocity_y = velocity_y_.data();
    v.mass = mass_.data();
    v.temperature = particles.temperature ? temperature_.data() : nullptr;
  }
  const bool in_order = particles.friction_history_x != nullptr;
  if (in_order != (particles.friction_history_y != nullptr))
    throw InternalError("contact: give both friction history arrays or neither");
  if constexpr (std::is_same_v<Real, double>) {
    // The caller's history, in its order: the step reads and writes it in place.
    v.friction_force_x = in_order ? particles.friction_history_x : friction_x_.data();
    v.friction_force_y = in_order ? particles.friction_history_y : friction_y_.data();
    // The step adds the loads itself, only where there is a contact.
    v.add_force_x = loads.force_x;
    v.add_force_y = loads.force_y;
    v.add_heat = loads.heat;
  } else {
    if (in_order)
      throw InternalError("contact: a friction history in the solver's order needs double");
    v.friction_force_x = friction_x_.data();
    v.friction_force_y = friction_y_.data();
  }
  keep_view_with_outputs(v);
  if (!in_order)
    gather_history(b, particles.count, particles.id, history_x_.data(), history_y_.data(),
                   friction_x_.data(), friction_y_.data());
  if (particles.motion_bound.displacement >= 0)
    model_.step(v, tool, dt, tool_node_temperature, accumulator, near_, particles.motion_bound);
  else
    model_.step(v, tool, dt, tool_node_temperature, accumulator);
  // Double: the loads are in; only a history kept by id is left to scatter. Float: the loads too.
  constexpr bool add_loads = !std::is_same_v<Real, double>;
  if (add_loads || !in_order)
    scatter(b, particles.count, particles.id, v, model_.grid().view(),
            Vec2{tool.position[0], tool.position[1]}, loads, add_loads,
            in_order ? nullptr : history_x_.data(), in_order ? nullptr : history_y_.data());
}

template <class Real>
LoopContact SolverContact<Real>::plan_loop_step(const SolverParticles<Real>& particles,
                                                const SolverLoads<Real>& loads,
                                                const ToolMotion& tool, double dt,
                                                const double* tool_node_temperature,
                                                InterfaceAccumulator* accumulator) {
  if constexpr (!std::is_same_v<Real, double>) {
    throw InternalError("contact: the in-loop contact needs a double solver");
  } else {
    if (!particles.friction_history_x || !particles.friction_history_y)
      throw InternalError("contact: the in-loop contact needs the friction history in order");
    if (particles.motion_bound.displacement < 0)
      throw InternalError("contact: the in-loop contact needs the solver's motion bound");
    check_particle_count(particles.count, id_count_);
    ContactParticles v = fields_in_place(particles);
    v.friction_force_x = particles.friction_history_x;
    v.friction_force_y = particles.friction_history_y;
    v.add_force_x = loads.force_x;
    v.add_force_y = loads.force_y;
    v.add_heat = loads.heat;
    keep_view_with_outputs(v);
    plan_ = model_.plan_loop_step(v, tool, dt, tool_node_temperature, accumulator, near_,
                                  particles.motion_bound);
    return plan_;
  }
}

template <class Real>
void SolverContact<Real>::finish_loop_step(InterfaceAccumulator* accumulator) {
  model_.finish_loop_step(plan_, accumulator, near_);
}

template <class Real>
void SolverContact<Real>::keep_view_with_outputs(ContactParticles& v) {
  v.contact_force_x = force_x_.data();
  v.contact_force_y = force_y_.data();
  v.contact_heat_rate = heat_.data();
  view_ = v;
  view_.add_force_x = view_.add_force_y = view_.add_heat = nullptr;  // a view, not a load sink
}

template <class Real>
ContactForces SolverContact<Real>::last_forces() const {
  return model_.sum_forces(view_);
}

template class SolverContact<float>;
template class SolverContact<double>;

}  // namespace cosim::contact
