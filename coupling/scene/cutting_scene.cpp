// Derives a cutting scene's low-level keys from its [cutting] table
// (cosim/coupling/cutting_scene.hpp).
#include "cosim/coupling/cutting_scene.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/coupling/sph_keys.hpp"
#include "cosim/coupling/tool_shape.hpp"

namespace cosim::coupling {

namespace {

// The SPH side's figures that the step and the memory depend on, read as its reader reads them.
struct SphFigures {
  double h_over_dx, cfl, thermal_safety, skin_over_dx;
  double density, youngs_modulus, poisson_ratio, specific_heat, conductivity;
  bool heat_conduction;
  double sound_speed() const {
    const double bulk = youngs_modulus / (3 * (1 - 2 * poisson_ratio));
    return std::sqrt(bulk / density);
  }
};

SphFigures read_sph_figures(const SceneSection& root) {
  namespace k = keys::sph;
  SphFigures f{};
  const auto sph = root.optional_section(k::table);
  if (!sph) root.fail("sph", "a cutting scene needs the workpiece's [sph] table (its physics)");
  f.h_over_dx = sph->number(k::h_over_dx);
  // A key of an absent table takes its declared default.
  auto number = [](const std::optional<SceneSection>& table, const keys::NumberKey& key) {
    return table ? table->number(key) : *key.fallback;
  };
  const auto time = sph->optional_section(k::time::table);
  f.cfl = number(time, k::time::cfl);
  f.thermal_safety = number(time, k::time::thermal_safety);
  f.skin_over_dx = number(sph->optional_section(k::domain::table), k::domain::skin_over_dx);
  const auto mat = sph->optional_section(k::material::table);
  f.density = number(mat, k::material::density);
  f.youngs_modulus = number(mat, k::material::youngs_modulus);
  f.poisson_ratio = number(mat, k::material::poisson_ratio);
  f.specific_heat = number(mat, k::material::specific_heat);
  f.conductivity = number(mat, k::material::conductivity);
  f.heat_conduction = sph->has(k::heat_conduction::table) && f.conductivity > 0;
  return f;
}

// Device bytes per particle of the SPH side: about 30 state arrays, their scratch and snapshot
// copies, the packed records (2 x 14 reals) and the Verlet and near lists at ~35 pairs (4 B),
// with a margin; the neighbour grid per cell. (Checked against the GPU's free memory in
// docs/benchmarks.md.)
constexpr double bytes_per_particle = 1600;
constexpr double bytes_per_cell = 16;

// The SPH side's throughput that the receive deadline allows for at the least: a slow CPU
// (2 cores here take 1.2 us per particle-step at 3,600 particles).
constexpr double seconds_per_particle_step = 2e-6;

}  // namespace

std::optional<CuttingPlan> derive_cutting_scene(Scene& scene) {
  const SceneSection root = scene.root();
  namespace k = keys::cutting;
  const auto cutting = root.optional_section(k::table);
  if (!cutting) return std::nullopt;
  const SceneSection& c = *cutting;
  const std::string origin = "derived from [cutting] at " + c.where();
  CuttingPlan plan;

  plan.cutting_speed = c.number(k::cutting_speed) / 60.0;
  const double h = plan.uncut_chip_thickness = c.number(k::uncut_chip_thickness);
  const double length_asked = c.number(k::workpiece_length);
  const double height_asked = c.number(k::workpiece_height, 3 * h);
  const bool has_spacing = c.has(k::spacing), has_rows = c.has(k::rows);
  if (has_spacing == has_rows)
    c.fail(has_rows ? "rows" : "spacing",
           "give the particle spacing either as spacing [m] or as rows (particles across the "
           "workpiece's height), exactly one of them");
  if (has_rows) {
    plan.rows = c.integer(k::rows);
    plan.spacing = height_asked / double(plan.rows - 1);
  } else {
    plan.spacing = c.number(k::spacing);
    plan.rows = std::int64_t(std::floor(height_asked / plan.spacing + 0.5)) + 1;
    if (plan.rows < 3)
      c.fail("spacing", "spacing " + with_unit(plan.spacing, "m") +
                            " leaves fewer than 3 rows across the workpiece height " +
                            with_unit(height_asked, "m"));
  }
  const double dx = plan.spacing;
  // The paper's counts (PHYSICS.md section 1): columns = floor(length / dx).
  plan.columns = std::int64_t(std::floor(length_asked / dx + 1e-9));
  if (plan.columns < 3) c.fail("workpiece_length", "fewer than 3 particles along the workpiece");
  if (double(plan.rows) * double(plan.columns) > 2e9)
    c.fail(has_rows ? "rows" : "spacing",
           count_text(double(plan.rows) * double(plan.columns)) +
               " particles: more than the solver's 2e9 (a coarser spacing?)");
  plan.workpiece_length = double(plan.columns - 1) * dx;
  plan.workpiece_height = double(plan.rows - 1) * dx;
  const double surface_y = plan.workpiece_height;
  if (!(h < 0.5 * plan.workpiece_height - dx))
    c.fail("uncut_chip_thickness",
           "the uncut chip thickness " + with_unit(h, "m") +
               " must stay below half the workpiece height less a spacing (" +
               with_unit(0.5 * plan.workpiece_height - dx, "m") +
               "): the left column below mid-height is held fixed");
  plan.gap = c.number(k::gap, dx);
  const double cut_asked = c.number(k::cut_length);
  if (!(cut_asked <= plan.workpiece_length - 2 * h))
    c.fail("cut_length", "the cut length " + with_unit(cut_asked, "m") +
                             " would take the tool within two uncut chip thicknesses of the "
                             "workpiece's fixed far end (at most " +
                             with_unit(plan.workpiece_length - 2 * h, "m") + ")");
  plan.initial_temperature = c.number(k::initial_temperature);
  plan.fem_steps_per_window = c.integer(k::fem_steps_per_window);
  plan.particle_speed_limit = c.number(k::particle_speed_limit, 10 * plan.cutting_speed);
  if (!(plan.particle_speed_limit > plan.cutting_speed))
    c.fail("particle_speed_limit",
           "must exceed the cutting speed " + with_unit(plan.cutting_speed, "m/s"));

  // The tool: its lowest point at the depth of cut, its foremost point `gap` before the
  // workpiece's left face.
  const auto tool = root.optional_section(keys::tool::table);
  const ToolShape shape = tool ? read_tool_shape(*tool) : ToolShape{};
  const auto lowest = lowest_point(shape);
  plan.tool_position[1] = surface_y - h - lowest[1];
  plan.tool_position[0] = -plan.gap - foremost_x(shape, lowest[1], lowest[1] + h);
  plan.rake_angle = shape.rake_angle;
  plan.rake_point = tool_edge(shape).rake_tangent;

  // The fixed SPH step: the SPH's own bounds at the particle speed limit (sph/solver.cpp
  // stable_dt), with a margin of 1e-3 so that the solver's check finds it within them.
  const SphFigures sph = read_sph_figures(root);
  const double smoothing = sph.h_over_dx * dx;
  double dt = sph.cfl * smoothing / (sph.sound_speed() + plan.particle_speed_limit);
  dt = std::min(dt, 0.25 * sph.skin_over_dx * dx / plan.particle_speed_limit);
  if (sph.heat_conduction)
    dt = std::min(dt, sph.thermal_safety * 0.25 * dx * dx * sph.density * sph.specific_heat /
                          sph.conductivity);
  plan.time_step = dt * (1 - 1e-3);

  // Windows: [coupling] window_steps if given, else 100 SPH steps; the run a whole number of
  // them covering the gap and the cut.
  const auto coupling_table = root.optional_section(keys::coupling::table);
  plan.window_steps = coupling_table && coupling_table->has(keys::coupling::window_steps)
                          ? coupling_table->integer(keys::coupling::window_steps)
                          : k::window_steps;
  const double travel = plan.gap + cut_asked;
  const double steps_needed = std::ceil(travel / (plan.cutting_speed * plan.time_step) - 1e-9);
  plan.windows = std::int64_t(std::ceil(steps_needed / double(plan.window_steps)));
  plan.steps = plan.windows * plan.window_steps;
  if (plan.steps > (std::int64_t(1) << 40))
    c.fail("cut_length", count_text(double(plan.steps)) + " SPH steps: too many");
  plan.end_time = double(plan.steps) * plan.time_step;
  plan.cut_length = plan.cutting_speed * plan.end_time - plan.gap;
  const double window = double(plan.window_steps) * plan.time_step;
  plan.fem_time_step = window / double(plan.fem_steps_per_window);
  plan.receive_deadline = std::max(30.0, 20.0 * double(plan.window_steps) *
                                             double(plan.particles()) * seconds_per_particle_step);
  plan.receive_deadline = std::min(plan.receive_deadline, 86400.0);
  if (coupling_table)  // the scene's own deadline, when it gives one
    if (const auto channel = coupling_table->optional_section(keys::coupling::channel_table))
      if (channel->has(keys::channel::receive_deadline))
        plan.receive_deadline = channel->number(keys::channel::receive_deadline);

  // The domain: the workpiece, room behind the tool's start for a chip that curls back, and
  // above the surface for the chip; a particle that leaves it is removed and counted.
  const double margin = 10 * dx;
  plan.domain_min = {plan.tool_position[0] - 0.5 * plan.workpiece_length - margin, -margin};
  plan.domain_max = {plan.workpiece_length + margin,
                     surface_y + std::max(plan.workpiece_length, 10 * h) + margin};
  const double cell = 2 * smoothing + sph.skin_over_dx * dx;
  const double cells = std::ceil((plan.domain_max[0] - plan.domain_min[0]) / cell) *
                       std::ceil((plan.domain_max[1] - plan.domain_min[1]) / cell);
  plan.memory_estimate = double(plan.particles()) * bytes_per_particle + cells * bytes_per_cell;

  // The derived keys.
  const double T0 = plan.initial_temperature;
  const double L = plan.workpiece_length, half = 0.5 * dx;
  scene.derive("sph.dx", dx, origin);
  scene.derive("sph.reference_temperature", T0, origin);
  scene.derive("sph.time.end", plan.end_time, origin);
  scene.derive("sph.time.max_dt", plan.time_step, origin);
  scene.derive("sph.domain.min", std::vector<double>{plan.domain_min[0], plan.domain_min[1]},
               origin);
  scene.derive("sph.domain.max", std::vector<double>{plan.domain_max[0], plan.domain_max[1]},
               origin);
  scene.derive("sph.domain.on_leaving", std::string("remove"), origin);
  scene.derive_records("sph.body",
                       {{{"shape", std::string("rectangle")},
                         {"min", std::vector<double>{0.0, 0.0}},
                         {"max", std::vector<double>{L, surface_y}},
                         {"temperature", T0}}},
                       origin);
  // Fixed (velocity zero) and held at T0: the bottom row, the left column below mid-height and
  // the rightmost column (PHYSICS.md section 1).
  auto fixed = [&](std::array<double, 2> min, std::array<double, 2> max) {
    return SceneRecord{{"velocity_kind", std::string("fixed")},
                       {"temperature", T0},
                       {"region.min", std::vector<double>{min[0], min[1]}},
                       {"region.max", std::vector<double>{max[0], max[1]}}};
  };
  scene.derive_records(
      "sph.boundary",
      {fixed({-half, -half}, {L + half, half}), fixed({-half, -half}, {half, 0.5 * surface_y}),
       fixed({L - half, -half}, {L + half, surface_y + half})},
      origin);
  scene.derive("tool.initial_position",
               std::vector<double>{plan.tool_position[0], plan.tool_position[1]}, origin);
  scene.derive("tool.velocity", std::vector<double>{plan.cutting_speed, 0.0}, origin);
  scene.derive("tool.initial_temperature", T0, origin);
  scene.derive("coupling.window_steps", plan.window_steps, origin);
  if (root.has(keys::fem::table)) {
    scene.derive("fem.time_step", plan.fem_time_step, origin);
    // A default the scene may give otherwise (the plan then reports the scene's).
    scene.derive_default("coupling.channel.receive_deadline", plan.receive_deadline, origin);
  }
  return plan;
}

std::string describe(const CuttingPlan& p) {
  std::ostringstream out;
  out << "cut: " << with_unit(p.cutting_speed * 60, "m/min") << " ("
      << with_unit(p.cutting_speed, "m/s") << "), uncut chip thickness "
      << with_unit(p.uncut_chip_thickness, "m") << ", cut length " << with_unit(p.cut_length, "m")
      << " after a gap of " << with_unit(p.gap, "m") << "\n"
      << "workpiece: " << with_unit(p.workpiece_length, "m") << " x "
      << with_unit(p.workpiece_height, "m") << ", spacing " << with_unit(p.spacing, "m") << ", "
      << count_text(double(p.particles())) << " particles (" << p.rows << " rows x " << p.columns
      << " columns), held at " << with_unit(p.initial_temperature, "K") << " on the fixed rows\n"
      << "tool: edge point at (" << with_unit(p.tool_position[0], "m") << ", "
      << with_unit(p.tool_position[1], "m") << ") at t = 0, moving at "
      << with_unit(p.cutting_speed, "m/s") << " in +x\n"
      << "time: SPH step " << with_unit(p.time_step, "s") << " (particles up to "
      << with_unit(p.particle_speed_limit, "m/s") << "), " << count_text(double(p.steps))
      << " steps to " << with_unit(p.end_time, "s") << "; " << count_text(double(p.windows))
      << " windows of " << p.window_steps << " steps, " << p.fem_steps_per_window
      << " FEM step(s) of " << with_unit(p.fem_time_step, "s") << " per window\n"
      << "channel: receive deadline " << with_unit(p.receive_deadline, "s") << "\n"
      << "memory: about " << with_unit(p.memory_estimate, "B", 3) << " on the SPH side";
  return out.str();
}

}  // namespace cosim::coupling
