// The three places the SPH step can evaluate the contact (the external-load hook between the
// loops, inside the position loop, beside the force loop on a side stream: its loads applied
// after the force loop, or final at the contact and applied by the side stream's own update of
// the listed particles, or the two in turn as a coupled run takes them) give the same run: a
// thermo-mechanical Ti6Al4V block cut open at its top, the paper's tool pressed in and moving at
// the cutting speed, conduction into it from a hotter tool and friction heat, 200 steps; and a
// partner that fails after a step's contact leaves no loads behind on any of them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/contact/tool_outline.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/memory.hpp"
#include "cosim/sph/solver.hpp"
#include "loop_contact.hpp"
#include "sph_contact_adapter.hpp"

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

// beside_force_loop: the loads applied after the force loop (a finish that may change them);
// beside_with_update: final at the contact (LoopContact::loads_final), the listed particles'
// force-loop update on the side stream; beside_alternating: final on two steps of three.
enum class Pass {
  hook,
  in_position_loop,
  beside_force_loop,
  beside_with_update,
  beside_alternating
};

const char* pass_name(Pass pass) {
  switch (pass) {
    case Pass::hook:
      return "as the hook";
    case Pass::in_position_loop:
      return "in the position loop";
    case Pass::beside_force_loop:
      return "beside the force loop, loads applied after it";
    case Pass::beside_with_update:
      return "beside the force loop, with the listed particles' update";
    case Pass::beside_alternating:
      return "beside the force loop, the two ways in turn";
  }
  return "?";
}

struct CutRun {
  sph::HostParticles state;
  std::vector<double> interface_terms;  // the window's per-segment sums, as sent to the tool
  double largest_contact_force = 0;     // [N/m] over the steps, on any particle
};

ContactParameters cut_contact(double specific_heat) {
  ContactParameters p;
  p.friction_coefficient = 0.3;
  p.contact_conductance = 1e7;
  p.contact_length = spacing;
  p.thermal_contact_distance = 0.5 * spacing;
  p.specific_heat = specific_heat;
  return p;
}

// The block, the tool (its boundary at 500 K, the rake face 0.3 spacings into the layer, the edge
// 0.3 spacings below the machined surface, moving at the cutting speed) and the contact between
// them on one of the three passes; after_contact runs after each step's contact, before its loads
// are used (in the hook, or in the loop contact's finish).
struct Cut {
  sph::Solver<double> solver;
  coupling::InterfaceDefinition tool = paper_tool();
  ContactModel model;
  SolverContact<double> contact;
  InterfaceAccumulator accumulator;
  DeviceArray<double> tool_temperature;
  std::size_t history_x, history_y;
  double start_x = 0, tool_y = 0;
  sph::ExternalLoads<double> loads;  // the solver's load arrays, as the last step gave them

  explicit Cut(const Backend& backend)
      : solver(cut_block(), backend),
        model(backend, tool, cut_contact(solver.config().material.specific_heat)),
        contact(model, solver.particle_count()),
        accumulator(backend, tool.segment_count()),
        tool_temperature(backend,
                         std::span<const double>(std::vector<double>(tool.node_count(), 500.0))),
        history_x(solver.add_particle_array()),
        history_y(solver.add_particle_array()) {
    const ToolBoundary boundary(Backend::cpu(), tool);
    const double machined = (side - 1 - layer_rows) * spacing;
    start_x = (side / 2) * spacing - boundary.bounding_box().max_x + 0.3 * spacing;
    tool_y = machined - boundary.bounding_box().min_y - 0.3 * spacing;
  }

  ToolMotion motion(double time) const {
    ToolMotion m;
    m.position[0] = start_x + cutting_speed * time;
    m.position[1] = tool_y;
    m.velocity[0] = cutting_speed;
    return m;
  }

  SolverParticles<double> particles_of(const sph::ParticleView<double>& p) {
    SolverParticles<double> s = sph::coupled::contact_particles(p);
    s.friction_history_x = solver.particle_array(history_x);
    s.friction_history_y = solver.particle_array(history_y);
    s.motion_bound = sph::coupled::motion_bound(solver);
    return s;
  }

  void install(Pass pass, std::function<void()> after_contact) {
    if (pass == Pass::hook) {
      solver.set_external_load_hook([this, after_contact](const sph::ParticleView<double>& p,
                                                          const sph::ExternalLoads<double>& l,
                                                          double time, double dt) {
        loads = l;
        contact.step(particles_of(p), SolverLoads<double>{l.force_x, l.force_y, l.heat},
                     motion(time), dt, tool_temperature.data(), &accumulator);
        after_contact();
      });
      return;
    }
    sph::Solver<double>::LoopContactHook loop = sph::coupled::loop_contact_hook(
        [this, pass, planned = 0](const sph::ParticleView<double>& p,
                                  const sph::ExternalLoads<double>& l, double time,
                                  double dt) mutable {
          loads = l;
          LoopContact plan = contact.plan_loop_step(
              particles_of(p), SolverLoads<double>{l.force_x, l.force_y, l.heat}, motion(time), dt,
              tool_temperature.data(), &accumulator);
          plan.loads_final = pass == Pass::beside_with_update ||
                             (pass == Pass::beside_alternating && planned % 3 != 0);
          ++planned;
          return plan;
        });
    loop.placement = pass == Pass::in_position_loop
                         ? sph::Solver<double>::LoopContactPlacement::in_position_loop
                         : sph::Solver<double>::LoopContactPlacement::beside_force_loop;
    loop.finish = [this, after_contact] {
      contact.finish_loop_step(&accumulator);
      after_contact();
    };
    solver.set_loop_contact(std::move(loop));
  }
};

CutRun run_cut(const Backend& backend, Pass pass, int steps) {
  Cut cut(backend);
  CutRun run;
  cut.install(pass, [&] {
    const ContactForces f = cut.contact.last_forces();
    run.largest_contact_force =
        std::max(run.largest_contact_force, std::hypot(f.normal_x, f.normal_y));
  });
  for (int k = 0; k < steps; ++k) cut.solver.step();
  run.state = cut.solver.to_host();
  const coupling::WorkpieceToTool message =
      cut.accumulator.finish_window(0, 0.0, cut.motion(cut.solver.time()).position);
  for (const auto* terms : {&message.contact_matrix_aa, &message.contact_matrix_bb,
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
  for (const Pass pass : {Pass::in_position_loop, Pass::beside_force_loop, Pass::beside_with_update,
                          Pass::beside_alternating}) {
    const CutRun other = run_cut(backend(), pass, steps);
    const char* name = pass_name(pass);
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

// A partner that fails after the contact of a step (its hook or its finish throws): the error
// reaches the caller, and the loads that step's contact wrote do not stay for a later one (the
// next hook finds them zero, as its contract says), whichever pass ran the contact. (With the
// loads final at the contact the side stream has used them before finish: none to see there.)
TEST_P(SphContactPasses, APartnerThatFailsLeavesNoLoadsBehind) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  for (const Pass pass :
       {Pass::hook, Pass::in_position_loop, Pass::beside_force_loop, Pass::beside_with_update}) {
    SCOPED_TRACE(pass_name(pass));
    Cut cut(b);
    const std::size_t n = cut.solver.particle_count();
    auto largest_of = [&](const double* device_array) {
      std::vector<double> host(n);
      copy_bytes(host.data(), MemorySpace::host, device_array, memory_space(b), n * sizeof(double),
                 b);
      double largest = 0;
      for (double v : host) largest = std::max(largest, std::abs(v));
      return largest;
    };
    int calls = 0;
    double written_force = 0, written_heat = 0;  // what the failing step's contact wrote
    cut.install(pass, [&] {
      if (++calls < 30) return;
      written_force = largest_of(cut.loads.force_x) + largest_of(cut.loads.force_y);
      written_heat = largest_of(cut.loads.heat);
      throw std::runtime_error("the partner failed");
    });
    EXPECT_THROW(
        {
          for (int k = 0; k < 40; ++k) cut.solver.step();
        },
        std::runtime_error);
    EXPECT_EQ(calls, 30);
    if (pass != Pass::beside_with_update) {
      EXPECT_GT(written_force, 0);  // the failing step's contact did write loads
      EXPECT_GT(written_heat, 0);
    }
    if (pass == Pass::hook)
      cut.solver.set_external_load_hook({});
    else
      cut.solver.set_loop_contact({});
    double left_force = -1, left_heat = -1;
    cut.solver.set_external_load_hook(
        [&](const sph::ParticleView<double>&, const sph::ExternalLoads<double>& l, double, double) {
          if (left_force >= 0) return;
          left_force = largest_of(l.force_x) + largest_of(l.force_y);
          left_heat = largest_of(l.heat);
        });
    cut.solver.step();
    EXPECT_EQ(left_force, 0.0) << "forces left from the failed step";
    EXPECT_EQ(left_heat, 0.0) << "heat left from the failed step";
  }
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(SphContactPasses);

}  // namespace
}  // namespace cosim::contact
