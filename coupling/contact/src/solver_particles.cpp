// SolverContact: gather a solver's particles into double arrays (friction history by id), run the
// contact step, scatter the history back by id and add the loads, one forall each way.
#include "cosim/contact/solver_particles.hpp"

#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"

namespace cosim::contact {

namespace {

// Free functions: nvcc refuses extended lambdas inside constructors and member templates' bodies
// whose address cannot be taken.
// Where the gathered fields go (the SolverContact's own arrays).
struct Gathered {
  double *x, *y, *velocity_x, *velocity_y, *mass, *temperature, *friction_x, *friction_y;
};

template <class Real>
void gather(const Backend& backend, SolverParticles<Real> in, Gathered out, const double* history_x,
            const double* history_y) {
  forall(backend, in.count, [=] COSIM_LAMBDA(std::size_t i) {
    const std::uint32_t id = in.id[i];
    out.x[i] = double(in.x[i]);
    out.y[i] = double(in.y[i]);
    out.velocity_x[i] = double(in.velocity_x[i]);
    out.velocity_y[i] = double(in.velocity_y[i]);
    out.mass[i] = double(in.mass[i]);
    if (in.temperature) out.temperature[i] = double(in.temperature[i]);
    out.friction_x[i] = history_x[id];
    out.friction_y[i] = history_y[id];
  });
}

template <class Real>
void scatter(const Backend& backend, std::size_t count, const std::uint32_t* ids,
             ContactParticles in, SolverLoads<Real> loads, double* history_x, double* history_y) {
  forall(backend, count, [=] COSIM_LAMBDA(std::size_t i) {
    const std::uint32_t id = ids[i];
    history_x[id] = in.friction_force_x[i];
    history_y[id] = in.friction_force_y[i];
    loads.force_x[i] += Real(in.contact_force_x[i] + in.friction_force_x[i]);
    loads.force_y[i] += Real(in.contact_force_y[i] + in.friction_force_y[i]);
    if (loads.heat) loads.heat[i] += Real(in.contact_heat_rate[i]);
  });
}

}  // namespace

template <class Real>
SolverContact<Real>::SolverContact(const ContactModel& model, std::size_t id_count)
    : model_(model), id_count_(id_count) {
  const Backend& b = model.backend();
  for (DeviceArray<double>* a :
       {&x_, &y_, &velocity_x_, &velocity_y_, &mass_, &temperature_, &friction_x_, &friction_y_,
        &force_x_, &force_y_, &heat_, &history_x_, &history_y_})
    *a = DeviceArray<double>(b, id_count);
  history_x_.set_zero();
  history_y_.set_zero();
  temperature_.set_zero();
}

template <class Real>
void SolverContact<Real>::step(const SolverParticles<Real>& particles,
                               const SolverLoads<Real>& loads, const ToolMotion& tool, double dt,
                               const double* tool_node_temperature,
                               InterfaceAccumulator* accumulator) {
  if (particles.count > id_count_)
    throw InternalError("contact: " + std::to_string(particles.count) +
                        " particles, more than the " + std::to_string(id_count_) +
                        " ids the contact was set up for");
  ContactParticles v;
  v.count = particles.count;
  v.x = x_.data();
  v.y = y_.data();
  v.velocity_x = velocity_x_.data();
  v.velocity_y = velocity_y_.data();
  v.mass = mass_.data();
  v.temperature = particles.temperature ? temperature_.data() : nullptr;
  v.friction_force_x = friction_x_.data();
  v.friction_force_y = friction_y_.data();
  v.contact_force_x = force_x_.data();
  v.contact_force_y = force_y_.data();
  v.contact_heat_rate = heat_.data();
  view_ = v;
  const Backend& b = model_.backend();
  gather(b, particles,
         Gathered{x_.data(), y_.data(), velocity_x_.data(), velocity_y_.data(), mass_.data(),
                  temperature_.data(), friction_x_.data(), friction_y_.data()},
         history_x_.data(), history_y_.data());
  model_.step(v, tool, dt, tool_node_temperature, accumulator);
  scatter(b, particles.count, particles.id, v, loads, history_x_.data(), history_y_.data());
}

template <class Real>
ContactForces SolverContact<Real>::last_forces() const {
  return model_.sum_forces(view_);
}

template class SolverContact<float>;
template class SolverContact<double>;

}  // namespace cosim::contact
