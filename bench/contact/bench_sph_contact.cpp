// The SPH step with the contact: a thermo-mechanical Ti6Al4V block with the paper's tool (about
// 300 boundary segments) pressed into a 30 um layer on its top and moving at the cutting speed.
// Times the SPH step alone, the contact step (SolverContact: over the near list with the solver's
// motion bound, or every particle with --near-list off; gather and scatter by id with --history
// by_id), a forced near-list rebuild, the SPH step with the contact in its hook (counting the
// list's rebuilds there), inside its position loop and beside its force loop (each also in
// blocks of 10 steps that alternate with blocks of the contact off: the same state for both), and
// the window hand-over; then, with the protocol's
// round trip per window (bench_protocol's figure, given on the command line), the contact plus the
// exposed channel time as a share of the SPH step for windows of N steps (serial explicit: the
// whole round trip is exposed; a parallel scheme hides up to all of it).
//
//   bench_sph_contact [--backend cuda|cpu|auto] [--particles 150000,4000] [--precision double]
//                     [--steps 200] [--exchange-us 58.4] [--windows 1,10,100]
//                     [--history in_order|by_id] [--near-list on|off]
//                     [--interface-sums ordered|atomic] [--lanes 8]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/contact/tool_outline.hpp"
#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/sph/solver.hpp"
#include "loop_contact.hpp"
#include "sph_contact_adapter.hpp"

namespace {

using namespace cosim;
using clock_type = std::chrono::steady_clock;

constexpr double spacing = 2.01e-6;    // [m] the paper's particle spacing
constexpr double cutting_speed = 4.0;  // [m/s] (241 m/min)

double seconds_since(clock_type::time_point start) {
  return std::chrono::duration<double>(clock_type::now() - start).count();
}

constexpr int depth_of_cut_rows = 15;  // 30 um

// A square block of about n particles, full thermo-mechanics (as bench_sph), bottom row fixed, cut
// open as at the start of a cut: the top 15 rows (30 um) only ahead of mid-length, where the
// tool's rake face will stand.
sph::Config block_scene(std::size_t n, const std::string& precision) {
  sph::Config c;
  c.name = "bench block with tool";
  c.precision = precision;
  c.dx = spacing;
  const long side = std::lround(std::sqrt(double(n)));
  const double length = double(side - 1) * c.dx;
  const double machined = double(side - 1 - depth_of_cut_rows) * c.dx;  // top row of the rest
  c.end_time = 1;
  sph::Modules& m = c.modules;
  m.mechanics = m.deviatoric_stress = m.plasticity = m.plastic_heat = m.heat_conduction = true;
  m.artificial_viscosity = m.artificial_stress = m.xsph = true;
  c.domain.min = {-0.2 * length - 10 * c.dx, -0.2 * length - 10 * c.dx};
  c.domain.max = {1.2 * length + 10 * c.dx, 1.2 * length + 10 * c.dx};
  sph::Body below;
  below.shape = "rectangle";
  below.min = {0, 0};
  below.max = {length, machined + 0.5 * c.dx};
  c.bodies.push_back(below);
  sph::Body uncut = below;
  uncut.min = {double(side / 2) * c.dx, machined + c.dx};
  uncut.max = {length, length + 0.5 * c.dx};
  c.bodies.push_back(uncut);
  sph::Boundary bottom;
  bottom.region.min = {-1, -1};
  bottom.region.max = {1, 0.5 * c.dx};
  bottom.prescribe_velocity = true;
  bottom.temperature = 300;
  c.boundaries.push_back(bottom);
  return c;
}

// The paper's tool (rake 0, clearance 11 deg, edge radius 5 um), 1 um segments near the edge.
coupling::InterfaceDefinition paper_tool() {
  contact::ToolOutlineSpec spec;
  spec.segment_length = 1e-6;
  spec.edge_segments = 24;
  spec.rake_length = 120e-6;
  spec.clearance_length = 60e-6;
  spec.body_length = 100e-6;
  return contact::make_tool_outline(spec);
}

double max_speed(const sph::HostParticles& p) {
  double largest = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    largest = std::max(largest, std::hypot(p.vx[i], p.vy[i]));
  return largest;
}

// A timed run of SPH steps: time per step and what the solver did meanwhile.
struct SphPhase {
  double us = 0;                                          // per step
  std::int64_t builds = 0, refreshes = 0, fallbacks = 0;  // neighbour builds, near-list
                                                          // refreshes and fallbacks
  // Adds a run of `steps` steps to this one's `total_steps` so far (us stays per step).
  void add(const SphPhase& run, int steps, int total_steps) {
    us = (us * total_steps + run.us * steps) / (total_steps + steps);
    builds += run.builds;
    refreshes += run.refreshes;
    fallbacks += run.fallbacks;
  }
};

// A loop contact timed in blocks of interleave_block steps that alternate with blocks of the
// contact off, so that both see (nearly) the same state: the SPH's own cost changes with the
// state (particles the tool speeds up get near lists refreshed more often), which a baseline
// taken after the contact phases does not share.
constexpr int interleave_block = 10;
struct Interleaved {
  SphPhase with{-1}, without{-1};
};

template <class Real>
SphPhase timed_steps(sph::Solver<Real>& solver, const Backend& backend, int steps) {
  backend.synchronize();
  const sph::SolverStatistics before = solver.statistics();
  const auto start = clock_type::now();
  for (int k = 0; k < steps; ++k) solver.step();
  backend.synchronize();
  SphPhase phase;
  phase.us = 1e6 * seconds_since(start) / steps;
  const sph::SolverStatistics& after = solver.statistics();
  phase.builds = after.neighbour_builds - before.neighbour_builds;
  phase.refreshes = after.near_refreshes - before.near_refreshes;
  phase.fallbacks = after.near_fallbacks - before.near_fallbacks;
  return phase;
}

struct Figures {
  std::size_t particles = 0, segments = 0, in_contact = 0, penetrating = 0, listed = 0;
  double contact_us = 0, model_us = 0, full_us = 0, rebuild_us = 0, window_us = 0, max_speed = 0;
  // The SPH steps: alone, with the contact in the hook, with the contact inside the position
  // loop and beside the force loop (Solver::set_loop_contact; double with the history in order
  // and the near list only, else us < 0: beside, its loads applied after the force loop; and
  // beside_update, final at the contact, with the listed particles' update on the side stream,
  // the coupled run's usual step), alone again on the state those left (the loop contacts'
  // baseline).
  SphPhase sph, hook, in_loop{-1}, beside{-1}, beside_update{-1}, again;
  Interleaved in_loop_interleaved, beside_interleaved, beside_update_interleaved;
  std::int64_t list_builds = 0, list_steps = 0;  // near-list builds and steps in the hook phase

  // The contact per step with the near list's rebuilds spread over the steps (as in the hook).
  double amortised_contact_us() const {
    if (list_steps == 0) return contact_us;
    return contact_us + double(list_builds) / double(list_steps) * (rebuild_us - contact_us);
  }
  double rebuild_share() const {
    const double total = amortised_contact_us();
    return total > 0 ? (total - contact_us) / total : 0.0;
  }
};

// history_in_order: the friction history in the solver's own partner arrays (as the coupled run
// keeps it; double only), else by particle id inside SolverContact (gathered and scattered).
template <class Real>
Figures measure(std::size_t n, const Backend& backend, int steps, double press,
                const char* precision, bool history_in_order, bool near_list,
                contact::InterfaceSummation summation, unsigned lanes) {
  sph::Solver<Real> solver(block_scene(n, precision), backend);
  const coupling::InterfaceDefinition tool = paper_tool();
  contact::ContactParameters parameters;
  parameters.contact_conductance = 1e7;
  parameters.contact_length = spacing;
  parameters.thermal_contact_distance = 0.5 * spacing;
  parameters.specific_heat = solver.config().material.specific_heat;
  contact::ContactModel model(backend, tool, parameters);
  model.set_near_list_lanes(lanes);
  contact::SolverContact<Real> contact(model, solver.particle_count());
  contact::InterfaceAccumulator accumulator(backend, tool.segment_count(), summation);
  const std::vector<double> node_temperature(tool.node_count(), 400.0);
  DeviceArray<double> tool_temperature(backend, std::span<const double>(node_temperature));
  DeviceArray<Real> load_x(backend, solver.particle_count()),
      load_y(backend, solver.particle_count()), load_heat(backend, solver.particle_count());

  // The tool's rake face (x = 0 in the tool frame) `press` spacings into the uncut layer, its
  // lowest point `press` spacings below the machined surface: a cut's first contact.
  const long side = std::lround(std::sqrt(double(n)));
  const double machined = double(side - 1 - depth_of_cut_rows) * spacing;
  const contact::ToolBoundary boundary(Backend::cpu(), tool);
  contact::ToolMotion motion;
  motion.position[0] = double(side / 2) * spacing - boundary.bounding_box().max_x + press * spacing;
  motion.position[1] = machined - boundary.bounding_box().min_y - press * spacing;
  motion.velocity[0] = cutting_speed;
  const double start_x = motion.position[0];
  const bool in_order = history_in_order && std::is_same_v<Real, double>;
  const std::size_t history_x = in_order ? solver.add_particle_array() : 0;
  const std::size_t history_y = in_order ? solver.add_particle_array() : 0;
  auto particles_of = [&](const sph::ParticleView<Real>& p) {
    contact::SolverParticles<Real> s = sph::coupled::contact_particles(p);
    if (in_order) {
      s.friction_history_x = solver.particle_array(history_x);
      s.friction_history_y = solver.particle_array(history_y);
    }
    if (near_list) s.motion_bound = sph::coupled::motion_bound(solver);
    return s;
  };

  Figures f;
  f.particles = solver.particle_count();
  f.segments = tool.segment_count();
  for (int k = 0; k < 20; ++k) solver.step();  // initial build, first checks
  f.sph = timed_steps(solver, backend, steps);

  // The contact alone, on the solver's current state, into scratch load arrays.
  const contact::SolverLoads<Real> scratch{load_x.data(), load_y.data(), load_heat.data()};
  const double dt = solver.dt();
  contact.step(particles_of(solver.view()), scratch, motion, dt, tool_temperature.data(),
               &accumulator);
  backend.synchronize();
  auto start = clock_type::now();
  for (int k = 0; k < steps; ++k)
    contact.step(particles_of(solver.view()), scratch, motion, dt, tool_temperature.data(),
                 &accumulator);
  backend.synchronize();
  f.contact_us = 1e6 * seconds_since(start) / steps;
  // A step that rebuilds the near list (forced), for the rebuild's cost.
  if (near_list) {
    start = clock_type::now();
    for (int k = 0; k < steps; ++k) {
      contact.near_list().invalidate();
      contact.step(particles_of(solver.view()), scratch, motion, dt, tool_temperature.data(),
                   &accumulator);
    }
    backend.synchronize();
    f.rebuild_us = 1e6 * seconds_since(start) / steps;
    f.listed = contact.near_list().size();
  }
  // ContactModel::step alone on the gathered arrays (the contact step less gather and scatter):
  // over the near list (the solver's bound), and over every particle (one thread each).
  const contact::ContactParticles gathered = contact.last_particles();
  const contact::ParticleMotionBound bound = sph::coupled::motion_bound(solver);
  contact::NearList near(backend, model.grid().view().cell_size);
  model.step(gathered, motion, dt, tool_temperature.data(), &accumulator, near, bound);
  backend.synchronize();
  start = clock_type::now();
  for (int k = 0; k < steps; ++k)
    model.step(gathered, motion, dt, tool_temperature.data(), &accumulator, near, bound);
  backend.synchronize();
  f.model_us = 1e6 * seconds_since(start) / steps;
  start = clock_type::now();
  for (int k = 0; k < steps; ++k)
    model.step(gathered, motion, dt, tool_temperature.data(), &accumulator);
  backend.synchronize();
  f.full_us = 1e6 * seconds_since(start) / steps;
  accumulator.reset();

  // The step with the contact in its hook (the tool moving at the cutting speed).
  solver.set_external_load_hook([&](const sph::ParticleView<Real>& p,
                                    const sph::ExternalLoads<Real>& loads, double time,
                                    double step_dt) {
    motion.position[0] = start_x + cutting_speed * time;
    contact.step(particles_of(p),
                 contact::SolverLoads<Real>{loads.force_x, loads.force_y, loads.heat}, motion,
                 step_dt, tool_temperature.data(), &accumulator);
  });
  for (int k = 0; k < 20; ++k) solver.step();
  backend.synchronize();
  contact.near_list().reset_statistics();
  f.hook = timed_steps(solver, backend, steps);
  f.list_builds = contact.near_list().builds();
  f.list_steps = contact.near_list().steps();
  f.max_speed = max_speed(solver.to_host());

  // The step with the contact inside the position loop, then beside the force loop, on the
  // state the hook phase left.
  solver.set_external_load_hook({});
  if constexpr (std::is_same_v<Real, double>)
    if (in_order && near_list) {
      using Placement = sph::Solver<double>::LoopContactPlacement;
      auto timed_loop_contact = [&](Placement placement, bool loads_final) {
        sph::Solver<double>::LoopContactHook loop = sph::coupled::loop_contact_hook(
            [&, loads_final](const sph::ParticleView<double>& p,
                             const sph::ExternalLoads<double>& loads, double time, double step_dt) {
              motion.position[0] = start_x + cutting_speed * time;
              contact::LoopContact plan = contact.plan_loop_step(
                  particles_of(p),
                  contact::SolverLoads<double>{loads.force_x, loads.force_y, loads.heat}, motion,
                  step_dt, tool_temperature.data(), &accumulator);
              plan.loads_final = loads_final;  // the finish below leaves the loads as they are
              return plan;
            });
        loop.placement = placement;
        loop.finish = [&] { contact.finish_loop_step(&accumulator); };
        solver.set_loop_contact(loop);
        for (int k = 0; k < 20; ++k) solver.step();
        const SphPhase phase = timed_steps(solver, backend, steps);
        Interleaved interleaved;
        interleaved.with = interleaved.without = SphPhase{};
        for (int done = 0; done < steps; done += interleave_block) {
          solver.set_loop_contact(loop);
          interleaved.with.add(timed_steps(solver, backend, interleave_block), interleave_block,
                               done);
          solver.set_loop_contact({});
          interleaved.without.add(timed_steps(solver, backend, interleave_block), interleave_block,
                                  done);
        }
        return std::make_pair(phase, interleaved);
      };
      std::tie(f.in_loop, f.in_loop_interleaved) =
          timed_loop_contact(Placement::in_position_loop, false);
      std::tie(f.beside, f.beside_interleaved) =
          timed_loop_contact(Placement::beside_force_loop, false);
      std::tie(f.beside_update, f.beside_update_interleaved) =
          timed_loop_contact(Placement::beside_force_loop, true);
    }

  // The SPH step alone again (the same state, contact off), to show the timing noise and as
  // the in-loop contact's baseline.
  f.again = timed_steps(solver, backend, steps);

  // Who is in contact now (thermal pairs), for the record.
  {
    std::vector<contact::ContactPoint> points(f.particles);
    const sph::HostParticles host = solver.to_host();
    std::vector<double> x(host.x), y(host.y);
    contact::ContactModel cpu_model(Backend::cpu(), tool, parameters);
    cpu_model.find_contacts(x.data(), y.data(), x.size(), motion, points.data());
    for (const auto& p : points) {
      f.in_contact += p.thermal_segment >= 0;
      f.penetrating += p.inside;
    }
  }

  // The window hand-over on this side: the interface data to the host (finish_window) and the
  // tool's new boundary temperatures to the backend.
  const int windows = 20;
  double window_seconds = 0;
  for (int k = 0; k < windows; ++k) {
    solver.step();
    backend.synchronize();
    start = clock_type::now();
    const coupling::WorkpieceToTool message =
        accumulator.finish_window(std::uint64_t(k), solver.time(), motion.position);
    tool_temperature.copy_from_host(node_temperature);
    window_seconds += seconds_since(start);
    if (message.contact_matrix_aa.size() != tool.segment_count())
      throw InternalError("bench: the window message has the wrong size");
  }
  f.window_us = 1e6 * window_seconds / windows;
  return f;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) parts.push_back(item);
  return parts;
}

}  // namespace

int main(int argc, char** argv) {
  return cosim::run_guarded("bench_sph_contact", [&]() -> int {
    CLI::App app{"bench_sph_contact: the SPH step with the contact, and the exchange's share"};
    std::string backend_request = "auto", particle_list = "150000,4000", precisions = "double",
                window_list = "1,10,100";
    int steps = 200;
    double exchange_us = 58.4, press = 0.05;
    std::string history = "in_order", near_list = "on", sums = "ordered";
    unsigned lanes = cosim::contact::default_near_list_lanes;
    app.add_option("--backend", backend_request, "cpu, cuda or auto");
    int device = 0;
    cosim::add_device_options(app, device);
    app.add_option("--particles", particle_list, "comma-separated particle counts");
    app.add_option("--precision", precisions, "double, float or both (comma-separated)");
    app.add_option("--steps", steps, "timed steps per figure")->check(CLI::Range(1, 1000000));
    app.add_option("--exchange-us", exchange_us,
                   "protocol round trip per window [us] (bench_protocol's median, ipc, at the "
                   "tool's node count; default: this helper's machine, 286 nodes)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--press", press, "the tool's overlap with the workpiece at the start [dx]")
        ->check(CLI::Range(0.0, 1.0));
    app.add_option("--windows", window_list, "window lengths N [steps] to amortise over");
    app.add_option("--history", history,
                   "friction history: in_order (the solver's partner arrays, as the coupled run; "
                   "double only) or by_id (gathered and scattered by SolverContact)")
        ->check(CLI::IsMember({"in_order", "by_id"}));
    app.add_option("--near-list", near_list,
                   "on: the contact over its near list with the solver's motion bound (the "
                   "coupled run's path); off: every particle every step")
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option("--interface-sums", sums,
                   "ordered: the near-list step's per-segment sums in a fixed order "
                   "(reproducible; one more pass over the segments); atomic: atomics")
        ->check(CLI::IsMember({"ordered", "atomic"}));
    app.add_option("--lanes", lanes, "GPU threads per near particle in the narrow phase")
        ->check(CLI::IsMember({1u, 2u, 4u, 8u, 16u, 32u}));
    if (const auto stop = cosim::parse_command_line(app, argc, argv)) return *stop;
    cosim::setup_logging("bench_sph_contact", "warn");
    std::vector<int> windows;
    for (const std::string& w : split(window_list)) {
      windows.push_back(std::stoi(w));
      if (windows.back() < 1) throw cosim::InputError("--windows: lengths must be >= 1 step");
    }
    const cosim::Backend backend = cosim::select_backend(backend_request, device);
    std::printf("bench_sph_contact on %s\n", backend.description().c_str());
    std::printf(
        "  SPH: full thermo-mechanics, dx = 2.01 um; tool: rake 0, clearance 11 deg, edge "
        "5 um, 30 um depth of cut, pressed %.2f dx in, %.0f m/s; hc = 1e7 W/(m2 K); exchange "
        "round trip %.1f us per window (given); %d timed steps; near list %s, history %s, "
        "interface sums %s, %u lanes\n",
        press, cutting_speed, exchange_us, steps, near_list.c_str(), history.c_str(), sums.c_str(),
        lanes);
    std::printf("%9s %-6s %5s %11s %12s %12s %10s %9s %14s %9s %12s %9s %12s %9s %12s", "particles",
                "prec", "segs", "thermal/pen", "SPH [us]", "contact [us]", "model [us]",
                "ratio [%]", "SPH+hook [us]", "builds", "hand-over [us]", "full [us]",
                "rebuild [us]", "listed", "list b/steps");
    for (int w : windows) std::printf("  N=%-4d [%%]", w);
    std::printf("\n");
    for (const std::string& count : split(particle_list)) {
      const std::size_t n = std::stoul(count);
      for (const std::string& precision : split(precisions)) {
        Figures f;
        const bool listing = near_list == "on";
        const auto summation = sums == "ordered" ? cosim::contact::InterfaceSummation::ordered
                                                 : cosim::contact::InterfaceSummation::atomic;
        if (precision == "double")
          f = measure<double>(n, backend, steps, press, "double", history == "in_order", listing,
                              summation, lanes);
        else if (precision == "float")
          f = measure<float>(n, backend, steps, press, "float", false, listing, summation, lanes);
        else
          throw cosim::InputError("--precision: double or float, not " + precision);
        const double contact_us = f.amortised_contact_us();
        std::printf(
            "%9zu %-6s %5zu %5zu/%-5zu %12.2f %12.2f %10.2f %9.2f %14.2f %4ld/%-4ld %12.2f "
            "%9.2f %12.2f %9zu %5ld/%-6ld",
            f.particles, precision.c_str(), f.segments, f.in_contact, f.penetrating, f.sph.us,
            f.contact_us, f.model_us, 100 * contact_us / f.sph.us, f.hook.us, long(f.sph.builds),
            long(f.hook.builds), f.window_us, f.full_us, f.rebuild_us, f.listed,
            long(f.list_builds), long(f.list_steps));
        for (int w : windows)
          std::printf("  %10.2f", 100 * (contact_us + (exchange_us + f.window_us) / w) / f.sph.us);
        std::printf(
            "   SPH again %.2f us, max speed %.3g m/s; contact with rebuilds %.2f us, rebuild "
            "share %.1f%%; SPH near-list refreshes %ld/%ld, fallbacks %ld/%ld\n",
            f.again.us, f.max_speed, contact_us, 100 * f.rebuild_share(), long(f.sph.refreshes),
            long(f.hook.refreshes), long(f.sph.fallbacks), long(f.hook.fallbacks));
        // A loop contact's cost: the step with it less the step without it, same state.
        auto print_loop_contact = [&](const char* name, const SphPhase& with,
                                      const Interleaved& interleaved) {
          if (with.us < 0) return;
          const double cost = with.us - f.again.us;
          std::printf(
              "%9zu %-6s %s: SPH step with it %.2f us, without %.2f us: contact %.2f us = "
              "%.2f%% of the step",
              f.particles, precision.c_str(), name, with.us, f.again.us, cost,
              100 * cost / f.again.us);
          for (int w : windows)
            std::printf("; N=%d %.2f%%", w,
                        100 * (cost + (exchange_us + f.window_us) / w) / f.again.us);
          std::printf(
              " (with / without: SPH near-list refreshes %ld/%ld, fallbacks %ld/%ld, neighbour "
              "builds %ld/%ld)\n",
              long(with.refreshes), long(f.again.refreshes), long(with.fallbacks),
              long(f.again.fallbacks), long(with.builds), long(f.again.builds));
          const SphPhase &on = interleaved.with, &off = interleaved.without;
          const double interleaved_cost = on.us - off.us;
          std::printf(
              "%9zu %-6s %s, interleaved with the contact off in blocks of %d steps: SPH step "
              "with it %.2f us, without %.2f us: contact %.2f us = %.2f%% of the step",
              f.particles, precision.c_str(), name, interleave_block, on.us, off.us,
              interleaved_cost, 100 * interleaved_cost / off.us);
          for (int w : windows)
            std::printf("; N=%d %.2f%%", w,
                        100 * (interleaved_cost + (exchange_us + f.window_us) / w) / off.us);
          std::printf(
              " (with / without: SPH near-list refreshes %ld/%ld, neighbour builds %ld/%ld)\n",
              long(on.refreshes), long(off.refreshes), long(on.builds), long(off.builds));
        };
        print_loop_contact("in-loop contact", f.in_loop, f.in_loop_interleaved);
        print_loop_contact("contact beside the force loop, loads applied after it", f.beside,
                           f.beside_interleaved);
        print_loop_contact("contact beside the force loop with the listed particles' update",
                           f.beside_update, f.beside_update_interleaved);
        std::fflush(stdout);
      }
    }
    std::printf(
        "  thermal/pen: particles in thermal contact / penetrating at the end; builds: neighbour "
        "builds in the timed steps without / with the contact; contact: SolverContact::step "
        "(gather by id unless the history is in order, ContactModel::step, scatter), a step "
        "that reuses the near list; model: ContactModel::step alone over the near list; full: "
        "ContactModel::step over every particle (one thread each, no list); rebuild: a "
        "contact step that rebuilds the near list; listed: particles in the near list; list "
        "b/steps: near-list builds / steps in the hook phase; SPH near-list refreshes, "
        "fallbacks: without / with the contact; ratio = contact with rebuilds / "
        "SPH step, with rebuilds = contact + (builds / steps) (rebuild - contact);"
        " N=k: (contact with rebuilds + (round trip + hand-over) / k) / SPH step, serial "
        "explicit\n");
    return 0;
  });
}
