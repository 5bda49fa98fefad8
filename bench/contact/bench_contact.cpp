// Times the contact step (broad phase, narrow phase, penalty and friction, thermal accumulation)
// for a cutting-sized workpiece against a tool of about 300 boundary segments, and the force sum
// and window hand-over beside it; the same step over the near list (reused, and rebuilt every
// step). Prints one line per figure, with units.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/particle_arrays.hpp"
#include "cosim/contact/tool_outline.hpp"
#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"

namespace {

using namespace cosim;
using namespace cosim::contact;
using clock_type = std::chrono::steady_clock;

double microseconds_since(clock_type::time_point start, int repeats) {
  return std::chrono::duration<double, std::micro>(clock_type::now() - start).count() / repeats;
}

int run(int argc, char** argv) {
  std::string backend_name = "auto";
  int columns = 750, rows = 200, steps = 200;
  double spacing = 1.5e-6;
  bool keep_inside = false;
  CLI::App app{"bench_contact: time the contact kernels at cutting size"};
  app.add_option("--backend", backend_name, "cpu, cuda or auto")->capture_default_str();
  int device = 0;
  cosim::add_device_options(app, device);
  app.add_option("--columns", columns, "particle columns")
      ->capture_default_str()
      ->check(CLI::Range(10, 100000));
  app.add_option("--rows", rows, "particle rows")
      ->capture_default_str()
      ->check(CLI::Range(10, 100000));
  app.add_option("--spacing", spacing, "particle spacing dx [m]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--steps", steps, "timed steps")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_flag("--keep-inside", keep_inside,
               "keep the particles the tool occupies (thousands penetrating, many deep: the "
               "worst case of the narrow phase)");
  if (const auto stop = parse_command_line(app, argc, argv)) return *stop;
  const Backend backend = select_backend(backend_name, device);

  // The paper's tool: rake 0 deg, clearance 11 deg, edge radius 5 um; faces cut into 1 um
  // segments near the edge, coarser on the body: about 300 segments.
  ToolOutlineSpec spec;
  spec.segment_length = 1e-6;
  spec.edge_segments = 24;
  spec.rake_length = 120e-6;
  spec.clearance_length = 60e-6;
  spec.body_length = 100e-6;
  coupling::InterfaceDefinition tool = make_tool_outline(spec);
  ContactParameters parameters;
  parameters.contact_conductance = 1e7;
  parameters.contact_length = spacing;
  parameters.thermal_contact_distance = 0.5 * spacing;

  // Workpiece lattice; the tool's edge sits 0.1 mm below the top surface, mid-way along, and
  // particles the tool occupies are removed; then the tool moves half a spacing forward and a
  // third down, so that about half the particles along its faces penetrate a little, as in a cut.
  const double top = (rows - 0.5) * spacing;
  ToolMotion motion;
  motion.position[0] = 0.5 * columns * spacing;
  motion.position[1] = top - 100e-6;
  motion.velocity[0] = 241.0 / 60.0;
  std::vector<double> x, y;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      x.push_back((i + 0.5) * spacing);
      y.push_back((j + 0.5) * spacing);
    }
  const Backend cpu = Backend::cpu();
  {
    const ContactModel sorter(cpu, tool, parameters);
    std::vector<ContactPoint> points(x.size());
    sorter.find_contacts(x.data(), y.data(), x.size(), motion, points.data());
    std::vector<double> kept_x, kept_y;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (keep_inside || !points[i].inside) {
        kept_x.push_back(x[i]);
        kept_y.push_back(y[i]);
      }
    x.swap(kept_x);
    y.swap(kept_y);
  }
  motion.position[0] += 0.5 * spacing;
  motion.position[1] -= 0.3 * spacing;
  const std::size_t n = x.size();
  const double mass = 4430 * spacing * spacing;
  std::vector<double> vx(n, 0.0), vy(n, 0.0), temperature(n, 300.0);
  for (std::size_t i = 0; i < n; ++i) temperature[i] = 300.0 + 700.0 * (y[i] / top);

  const auto build_start = clock_type::now();
  const ContactModel model(backend, tool, parameters);
  backend.synchronize();
  const double build_us = microseconds_since(build_start, 1);
  ContactParticleArrays particles(backend, x, y, vx, vy, std::vector<double>(n, mass), temperature);
  const std::vector<double> node_temperature(tool.node_count(), 400.0);
  DeviceArray<double> tool_temperature(backend, std::span<const double>(node_temperature));
  InterfaceAccumulator accumulator(backend, tool.segment_count());
  const ContactParticles view = particles.view(false);
  const double dt = 1e-10;

  // Who is near: in a grid cell that lists segments, in thermal contact, penetrating.
  std::size_t in_grid = 0, thermal = 0, penetrating = 0;
  {
    ContactParticles with_points = particles.view(true);
    model.step(with_points, motion, dt, tool_temperature.data(), nullptr);
    for (const ContactPoint& p : particles.contact_points.to_host()) {
      in_grid += p.segment >= 0;
      thermal += p.thermal_segment >= 0;
      penetrating += p.inside;
    }
  }
  for (int k = 0; k < 5; ++k) model.step(view, motion, dt, tool_temperature.data(), &accumulator);
  backend.synchronize();

  auto start = clock_type::now();
  for (int k = 0; k < steps; ++k)
    model.step(view, motion, dt, tool_temperature.data(), &accumulator);
  backend.synchronize();
  const double step_us = microseconds_since(start, steps);

  // The same step over the near list (the particles do not move here: bound 0), reused, and with
  // a rebuild at every step.
  NearList near(backend, model.grid().view().cell_size);
  const ParticleMotionBound still{0, 0.0};
  model.step(view, motion, dt, tool_temperature.data(), &accumulator, near, still);
  backend.synchronize();
  start = clock_type::now();
  for (int k = 0; k < steps; ++k)
    model.step(view, motion, dt, tool_temperature.data(), &accumulator, near, still);
  backend.synchronize();
  const double near_us = microseconds_since(start, steps);
  start = clock_type::now();
  for (int k = 0; k < steps; ++k) {
    near.invalidate();
    model.step(view, motion, dt, tool_temperature.data(), &accumulator, near, still);
  }
  backend.synchronize();
  const double rebuild_us = microseconds_since(start, steps);

  start = clock_type::now();
  ContactForces forces;
  for (int k = 0; k < steps; ++k) forces = model.sum_forces(view);
  const double sum_us = microseconds_since(start, steps);

  const int windows = 20;
  coupling::WorkpieceToTool message;
  double window_us = 0;
  for (int k = 0; k < windows; ++k) {
    model.step(view, motion, dt, tool_temperature.data(), &accumulator);
    backend.synchronize();
    start = clock_type::now();
    message = accumulator.finish_window(std::uint64_t(k), 0.0, motion.position);
    window_us += microseconds_since(start, windows);
  }

  const double direction[2] = {1, 0};
  const CuttingForces cut = cutting_forces(forces, direction);
  std::printf("bench_contact on %s\n", backend.description().c_str());
  std::printf(
      "  particles: %zu (spacing %.3g um), within the search radius of the tool: %zu, "
      "in thermal contact: %zu, penetrating: %zu\n",
      n, spacing * 1e6, in_grid, thermal, penetrating);
  std::printf("  tool: %zu boundary segments, broad-phase grid %zu cells, %zu cell-segment pairs\n",
              tool.segment_count(), model.grid().cell_count(), model.grid().listed_pairs());
  std::printf("  broad-phase build (once, with the tool upload): %.1f us\n", build_us);
  std::printf(
      "  contact step (broad + narrow phase, penalty, friction, thermal accumulation): "
      "%.2f us per step (%d steps)\n",
      step_us, steps);
  std::printf(
      "  the same step over the near list (%zu listed, %u lanes, ordered interface sums): "
      "%.2f us per step; with a list rebuild at every step: %.2f us\n",
      near.size(), model.near_list_lanes(), near_us, rebuild_us);
  std::printf("  force sum (4 reductions): %.2f us per call\n", sum_us);
  std::printf("  window hand-over (interface data to host, averaged): %.2f us per window\n",
              window_us);
  std::printf(
      "  check: Fc %.4g N/mm, Fp %.4g N/mm, heat out of workpiece %.4g W/m over the window\n",
      cut.cutting * 1e-3, cut.passive * 1e-3, message.heat_out_of_workpiece / message.length);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cosim::setup_logging("bench_contact");
  return cosim::run_guarded("bench_contact", [&] { return run(argc, argv); });
}
