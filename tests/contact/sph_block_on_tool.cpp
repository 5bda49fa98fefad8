// The block-on-tool harness: the SPH scene, the tool, and the hook that adds the contact, the
// bottom traction, the drag and the damping to the solver's per-particle loads.
#include "sph_block_on_tool.hpp"

#include <algorithm>

#include "contact_test_support.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/primitives.hpp"
#include "loop_contact.hpp"
#include "sph_contact_adapter.hpp"

namespace cosim::contact::test {

namespace {

sph::Config block_config(const BlockOnToolSpec& s) {
  sph::Config c;
  c.name = "block pressed against a flat tool";
  c.dx = s.dx;
  c.end_time = 1;
  sph::Modules& m = c.modules;
  m.mechanics = m.deviatoric_stress = m.artificial_viscosity = true;
  // The block's top row 1% of a spacing below the tool's underside (y = 0), centred on x = 0
  // (the penalty acts on particle centres that penetrate, so the block starts just touching).
  sph::Body body;
  body.shape = "rectangle";
  body.min = {-0.5 * (s.columns - 1) * s.dx, -(s.rows - 0.99) * s.dx};
  body.max = {0.5 * (s.columns - 1) * s.dx, -0.01 * s.dx};
  c.bodies.push_back(body);
  c.domain.min = {-4.0 * s.columns * s.dx, -4.0 * s.rows * s.dx};
  c.domain.max = {4.0 * s.columns * s.dx, 4.0 * s.rows * s.dx};
  return c;
}

// The tool: a rectangle whose underside y = 0 spans four block widths, cut into dx segments.
coupling::InterfaceDefinition flat_tool(const BlockOnToolSpec& s) {
  const double half = 2.0 * s.columns * s.dx;
  return polygon({{-half, 0}, {half, 0}, {half, half}, {-half, half}}, 4 * s.columns);
}

ContactParameters parameters(const BlockOnToolSpec& s) {
  ContactParameters p;
  p.penalty_stiffness = 0.02;
  p.friction_coefficient = s.friction_coefficient;
  p.contact_length = s.dx;
  p.thermal_contact_distance = 0.5 * s.dx;
  return p;
}

// Momentum per particle (for the block's mean velocity).
void momenta(const Backend& b, const sph::ParticleView<double>& p, double* mx, double* my) {
  forall(b, p.count, [=] COSIM_LAMBDA(std::size_t i) {
    mx[i] = p.mass[i] * p.vx[i];
    my[i] = p.mass[i] * p.vy[i];
  });
}

struct BlockLoads {
  std::uint32_t loaded_ids;  // ids below this are the bottom row
  double traction;           // [N/m] per bottom-row particle, +y
  double drag_per_mass;      // [m/s2] the drag's acceleration
  double damping;            // c [1/s]
  double free_velocity_x;    // the x velocity the damping pulls towards
};

void add_block_loads(const Backend& b, const sph::ParticleView<double>& p,
                     const sph::ExternalLoads<double>& loads, BlockLoads l) {
  forall(b, p.count, [=] COSIM_LAMBDA(std::size_t i) {
    const double m = p.mass[i];
    double fx = m * l.drag_per_mass - l.damping * m * (p.vx[i] - l.free_velocity_x);
    double fy = -l.damping * m * p.vy[i];
    if (p.id[i] < l.loaded_ids) fy += l.traction;
    loads.force_x[i] += fx;
    loads.force_y[i] += fy;
  });
}

}  // namespace

BlockOnTool::BlockOnTool(const Backend& backend, const BlockOnToolSpec& spec)
    : spec_(spec), backend_(backend) {
  solver_ = std::make_unique<sph::Solver<double>>(block_config(spec), backend);
  model_ = std::make_unique<ContactModel>(backend, flat_tool(spec), parameters(spec));
  const std::size_t n = solver_->particle_count();
  contact_ = std::make_unique<SolverContact<double>>(*model_, n);
  momentum_x_ = DeviceArray<double>(backend, n);
  momentum_y_ = DeviceArray<double>(backend, n);
  // The friction history in the solver's own arrays (it reorders them with the particles), as
  // the coupled run keeps it; test_solver_contact.cpp covers the history kept by id.
  const std::size_t history_x = solver_->add_particle_array();
  const std::size_t history_y = solver_->add_particle_array();
  auto particles_of = [this, history_x, history_y](const sph::ParticleView<double>& p) {
    // No temperatures: the block is elastic and hc = 0.
    SolverParticles<double> particles = sph::coupled::contact_particles(p);
    particles.temperature = nullptr;
    particles.friction_history_x = solver_->particle_array(history_x);
    particles.friction_history_y = solver_->particle_array(history_y);
    if (spec_.near_list || spec_.loop_contact)
      particles.motion_bound = sph::coupled::motion_bound(*solver_);
    return particles;
  };
  if (spec_.loop_contact) {
    // The contact inside the solver's position loop; the block's own loads after it.
    sph::Solver<double>::LoopContactHook in_loop = sph::coupled::loop_contact_hook(
        [this, particles_of](const sph::ParticleView<double>& p,
                             const sph::ExternalLoads<double>& loads, double time, double dt) {
          planned_loads_ = loads;
          planned_time_ = time;
          return contact_->plan_loop_step(
              particles_of(p), SolverLoads<double>{loads.force_x, loads.force_y, nullptr},
              ToolMotion{}, dt, nullptr, nullptr);
        });
    in_loop.finish = [this] {
      contact_->finish_loop_step(nullptr);
      sample_and_load(solver_->view(), planned_loads_, planned_time_);
    };
    solver_->set_loop_contact(std::move(in_loop));
    return;
  }
  solver_->set_external_load_hook([this, particles_of](const sph::ParticleView<double>& p,
                                                       const sph::ExternalLoads<double>& loads,
                                                       double time, double dt) {
    contact_->step(particles_of(p), SolverLoads<double>{loads.force_x, loads.force_y, nullptr},
                   ToolMotion{}, dt, nullptr, nullptr);
    sample_and_load(p, loads, time);
  });
}

void BlockOnTool::sample_and_load(const sph::ParticleView<double>& p,
                                  const sph::ExternalLoads<double>& loads, double time) {
  momenta(backend_, p, momentum_x_.data(), momentum_y_.data());
  const double mass = total_mass();
  BlockSample sample;
  sample.time = time;
  sample.velocity_x = reduce_sum(backend_, momentum_x_.data(), p.count) / mass;
  sample.velocity_y = reduce_sum(backend_, momentum_y_.data(), p.count) / mass;
  const ContactForces f = contact_->last_forces();
  sample.reaction_y = f.normal_y + f.friction_y;
  sample.normal_y = f.normal_y;
  sample.friction_x = f.friction_x;
  // Before the drag: plain dynamic relaxation; with it, the damping leaves the block's mean
  // motion along x free (it sums to zero over the block).
  const bool dragging = time > spec_.drag_start;
  BlockLoads l;
  l.loaded_ids = std::uint32_t(spec_.columns);
  l.traction = spec_.pressure * spec_.dx;
  l.drag_per_mass = drag_at(time) / mass;
  l.damping = spec_.damping_rate;
  l.free_velocity_x = dragging ? sample.velocity_x : 0.0;
  add_block_loads(backend_, p, loads, l);
  samples_.push_back(sample);
}

double BlockOnTool::load() const { return spec_.pressure * spec_.columns * spec_.dx; }

double BlockOnTool::total_mass() const {
  return double(spec_.columns) * spec_.rows * solver_->config().material.density * spec_.dx *
         spec_.dx;
}

double BlockOnTool::drag_at(double time) const {
  if (time <= spec_.drag_start) return 0.0;
  return spec_.drag * std::min(1.0, (time - spec_.drag_start) / spec_.drag_ramp);
}

void BlockOnTool::run_until(double t) {
  while (solver_->time() < t) solver_->step();
}

void BlockOnTool::run_steps(int steps) {
  for (int k = 0; k < steps; ++k) solver_->step();
}

}  // namespace cosim::contact::test
