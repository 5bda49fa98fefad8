// The three places the SPH step can evaluate the contact (the external-load hook between the
// loops, inside the position loop, beside the force loop on a side stream) give the same run: a
// thermo-mechanical Ti6Al4V block cut open at its top, the paper's tool pressed in and moving at
// the cutting speed, conduction into it from a hotter tool and friction heat, 200 steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/contact/tool_outline.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::contact {
namespace {

constexpr double spacing = 2.01e-6;    // [m]
constexpr double cutting_speed = 4.0;  // [m/s]
constexpr int side = 26, layer_rows = 8;

// A side x side block, full thermo-mechanics, bottom row held; the top layer only on the right
// half (where the tool's rake face stands), as at the start of a cut.
sph::Config cut_block() {
  sph::Config c;
  c.name = "block under the tool";
  c.dx = spacing;
  c.end_time = 1;
  sph::Modules& m = c.modules;
  m.mechanics = m.deviatoric_stress = m.plasticity = m.plastic_heat = m.heat_conduction = true;
  m.artificial_viscosity = m.artificial_stress = m.xsph = true;
  const double length = (side - 1) * spacing, machined = (side - 1 - layer_rows) * spacing;
  c.domain.min = {-0.5 * length, -0.5 * length};
  c.domain.max = {1.5 * length, 1.5 * length};
  sph::Body below;
  below.shape = "rectangle";
  below.min = {0, 0};
  below.max = {length, machined + 0.5 * spacing};
  c.bodies.push_back(below);
  sph::Body layer = below;
  layer.min = {(side / 2) * spacing, machined + spacing};
  layer.max = {length, length + 0.5 * spacing};
  c.bodies.push_back(layer);
  sph::Boundary bottom;
  bottom.region.min = {-1, -1};
  bottom.region.max = {1, 0.5 * spacing};
  bottom.prescribe_velocity = true;
  bottom.temperature = 300;
  c.boundaries.push_back(bottom);
  return c;
}

coupling::InterfaceDefinition paper_tool() {
  ToolOutlineSpec spec;
  spec.segment_length = 1e-6;
  spec.edge_segments = 24;
  spec.rake_length = 60e-6;
  spec.clearance_length = 40e-6;
  spec.body_length = 60e-6;
  return make_tool_outline(spec);
}

enum class Pass { hook, in_position_loop, beside_velocity_loop };

struct CutRun {
  sph::HostParticles state;
  std::vector<double> interface_terms;  // the window's per-segment sums, as sent to the tool
  double largest_contact_force = 0;     // [N/m] over the steps, on any particle
};

CutRun run_cut(const Backend& backend, Pass pass, int steps) {
  sph::Solver<double> solver(cut_block(), backend);
  const coupling::InterfaceDefinition tool = paper_tool();
  ContactParameters parameters;
  parameters.friction_coefficient = 0.3;
  parameters.contact_conductance = 1e7;
  parameters.contact_length = spacing;
  parameters.thermal_contact_distance = 0.5 * spacing;
  parameters.specific_heat = solver.config().material.specific_heat;
  const ContactModel model(backend, tool, parameters);
  SolverContact<double> contact(model, solver.particle_count());
  InterfaceAccumulator accumulator(backend, tool.segment_count());
  DeviceArray<double> tool_temperature(
      backend, std::span<const double>(std::vector<double>(tool.node_count(), 500.0)));
  const std::size_t history_x = solver.add_particle_array();
  const std::size_t history_y = solver.add_particle_array();
  // The rake face 0.3 spacings into the layer, the edge 0.3 spacings below the machined surface.
  const ToolBoundary boundary(Backend::cpu(), tool);
  const double machined = (side - 1 - layer_rows) * spacing;
  const double start_x = (side / 2) * spacing - boundary.bounding_box().max_x + 0.3 * spacing;
  auto motion = [&](double time) {
    ToolMotion m;
    m.position[0] = start_x + cutting_speed * time;
    m.position[1] = machined - boundary.bounding_box().min_y - 0.3 * spacing;
    m.velocity[0] = cutting_speed;
    return m;
  };
  auto particles_of = [&](const sph::ParticleView<double>& p) {
    SolverParticles<double> s = solver_particles_of<double>(p);
    s.friction_history_x = solver.particle_array(history_x);
    s.friction_history_y = solver.particle_array(history_y);
    s.motion_bound = sph_motion_bound(solver);
    return s;
  };
  CutRun run;
  auto record_forces = [&] {
    const ContactForces f = contact.last_forces();
    run.largest_contact_force =
        std::max(run.largest_contact_force, std::hypot(f.normal_x, f.normal_y));
  };
  if (pass == Pass::hook) {
    solver.set_external_load_hook([&](const sph::ParticleView<double>& p,
                                      const sph::ExternalLoads<double>& loads, double time,
                                      double dt) {
      contact.step(particles_of(p), SolverLoads<double>{loads.force_x, loads.force_y, loads.heat},
                   motion(time), dt, tool_temperature.data(), &accumulator);
      record_forces();
    });
  } else {
    sph::Solver<double>::LoopContactHook loop;
    loop.placement = pass == Pass::in_position_loop
                         ? sph::Solver<double>::LoopContactPlacement::in_position_loop
                         : sph::Solver<double>::LoopContactPlacement::beside_velocity_loop;
    loop.plan = [&](const sph::ParticleView<double>& p, const sph::ExternalLoads<double>& loads,
                    double time, double dt) {
      return contact.plan_loop_step(particles_of(p),
                                    SolverLoads<double>{loads.force_x, loads.force_y, loads.heat},
                                    motion(time), dt, tool_temperature.data(), &accumulator);
    };
    loop.finish = [&] {
      contact.finish_loop_step(&accumulator);
      record_forces();
    };
    solver.set_loop_contact(std::move(loop));
  }
  for (int k = 0; k < steps; ++k) solver.step();
  run.state = solver.to_host();
  const coupling::WorkpieceToTool message =
      accumulator.finish_window(0, 0.0, motion(solver.time()).position);
  for (const auto* terms : {&message.conductance_aa, &message.conductance_bb,
                            &message.weighted_temperature_a, &message.friction_heat_a})
    run.interface_terms.insert(run.interface_terms.end(), terms->begin(), terms->end());
  return run;
}

// Largest |a - b| over the pairs, relative to the largest |a|.
double relative_difference(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double scale = 0, difference = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    scale = std::max(scale, std::abs(a[i]));
    difference = std::max(difference, std::abs(a[i] - b[i]));
  }
  return scale > 0 ? difference / scale : difference;
}

class SphContactPasses : public testing::OnEachBackend {};

TEST_P(SphContactPasses, HookPositionLoopAndBesideTheForceLoopGiveTheSameCut) {
  COSIM_SKIP_WITHOUT_GPU();
  const int steps = 200;
  const CutRun hook = run_cut(backend(), Pass::hook, steps);
  // The contact did work: the tool pushed, and heat went into the block (the tool is 200 K
  // hotter than the block, friction heats too) and reached the tool's books.
  EXPECT_GT(hook.largest_contact_force, 0);
  EXPECT_GT(*std::max_element(hook.state.temperature.begin(), hook.state.temperature.end()), 300.5);
  EXPECT_GT(*std::max_element(hook.interface_terms.begin(), hook.interface_terms.end()), 0);
  // The CPU runs the same code on the same values in the same order: the same bits. On the GPU
  // the contact and the loads' addition are compiled into other kernels: round-off.
  const double tolerance = GetParam() == BackendKind::cpu ? 0.0 : 1e-10;
  for (const Pass pass : {Pass::in_position_loop, Pass::beside_velocity_loop}) {
    const CutRun other = run_cut(backend(), pass, steps);
    const char* name =
        pass == Pass::in_position_loop ? "in the position loop" : "beside the force loop";
    SCOPED_TRACE(std::string("the contact ") + name + " against the hook");
    const double dx = relative_difference(hook.state.x, other.state.x);
    const double dvx = relative_difference(hook.state.vx, other.state.vx);
    const double dvy = relative_difference(hook.state.vy, other.state.vy);
    const double dt = relative_difference(hook.state.temperature, other.state.temperature);
    const double di = relative_difference(hook.interface_terms, other.interface_terms);
    std::printf(
        "%d steps, contact %s against the hook: relative differences x %.3g, vx %.3g, "
        "vy %.3g, T %.3g, interface sums %.3g; largest contact force %.4g / %.4g N/m\n",
        steps, name, dx, dvx, dvy, dt, di, other.largest_contact_force, hook.largest_contact_force);
    EXPECT_LE(dx, tolerance);
    EXPECT_LE(dvx, tolerance);
    EXPECT_LE(dvy, tolerance);
    EXPECT_LE(dt, tolerance);
    EXPECT_LE(di, tolerance);
    EXPECT_EQ(other.largest_contact_force > 0, true);
  }
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(SphContactPasses);

}  // namespace
}  // namespace cosim::contact
