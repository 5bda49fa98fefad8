// Reading the FEM part of a scene, every value with its unit and range.
#include "cosim/fem/fem_config.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/scene_defaults.hpp"
#include "cosim/coupling/tool_shape.hpp"

namespace cosim::fem {

namespace {

std::vector<std::string> string_list(const SceneSection& section, std::string_view key,
                                     std::vector<std::string> fallback) {
  if (!section.has(key)) return fallback;
  // The scene API has no arrays of strings, so a list is a comma-separated string "a, b, c".
  const std::string text = section.string(key);
  std::vector<std::string> out;
  if (text.find_first_not_of(' ') == std::string::npos) return out;  // "": no groups
  std::string item;
  for (char c : text + ",") {
    if (c == ',') {
      const auto first = item.find_first_not_of(' '), last = item.find_last_not_of(' ');
      if (first == std::string::npos) section.fail(key, "empty group name in the list");
      out.push_back(item.substr(first, last - first + 1));
      item.clear();
    } else {
      item += c;
    }
  }
  return out;
}

}  // namespace

FemConfig read_fem_config(const Scene& scene) {
  FemConfig c;
  const SceneSection root = scene.root();
  c.scene_name = root.string("name", "unnamed");
  c.where = scene.source_name();
  const SceneSection tool = root.section("tool");
  ToolGeometry& g = c.geometry;
  const coupling::ToolShape shape = coupling::read_tool_shape(tool);
  g.rake_angle = shape.rake_angle;
  g.clearance_angle = shape.clearance_angle;
  g.edge_radius = shape.edge_radius;
  g.height = shape.height;
  g.width = shape.width;
  g.mesh_size_edge = tool.number("mesh_size_edge", "m", Range{1e-8, 1e-2}, 10e-6);
  g.mesh_size_far = tool.number("mesh_size_far", "m", Range{1e-8, 1e-1}, 100e-6);
  g.mesh_grading = tool.number("mesh_grading", "1", Range{0.01, 2.0}, 0.25);
  c.mesh_file = tool.string("mesh", "");
  c.mesh_cache = tool.string("mesh_cache", "");
  if (c.mesh_file.empty()) check_tool_geometry(g, tool.where());
  c.initial_temperature = tool.number("initial_temperature", "K", Range::positive(), 300.0);
  if (tool.has("initial_position")) {
    const auto p = tool.numbers("initial_position", "m", Range::any(), 2);
    c.initial_position[0] = p[0];
    c.initial_position[1] = p[1];
  }
  if (tool.has("velocity")) {
    const auto v = tool.numbers("velocity", "m/s", Range::any(), 2);
    c.velocity[0] = v[0];
    c.velocity[1] = v[1];
  }
  // Required: a tool of unstated material is a scene error, not a silent WC/Co. Its keys default
  // to WC/Co (PHYSICS.md), so `[tool.material]` alone takes that material knowingly.
  if (!tool.has("material"))
    tool.fail("material",
              "the tool's material table [tool.material] is missing (density "
              "[kg/m3], specific_heat [J/(kg K)], conductivity [W/(m K)]; an empty "
              "table takes WC/Co of PHYSICS.md)");
  {
    const SceneSection material = tool.section("material");
    namespace d = coupling::defaults;
    c.material.density = material.number("density", "kg/m3", Range::positive(), d::tool_density);
    c.material.specific_heat =
        material.number("specific_heat", "J/(kg K)", Range::positive(), d::tool_specific_heat);
    c.material.conductivity =
        material.number("conductivity", "W/(m K)", Range::positive(), d::tool_conductivity);
  }

  const SceneSection fem = root.section("fem");
  c.side = fem.choice("side", {"fem_solver", "reference", "fenicsx"}, "fem_solver");
  c.backend = fem.choice("backend", {"cpu", "cuda", "auto"}, "auto");
  const std::string scheme =
      fem.choice("scheme", {"forward_euler", "backward_euler", "crank_nicolson"}, "forward_euler");
  c.time.scheme = scheme == "forward_euler"    ? TimeScheme::forward_euler
                  : scheme == "backward_euler" ? TimeScheme::backward_euler
                                               : TimeScheme::crank_nicolson;
  c.time.mass = fem.choice("mass", {"lumped", "consistent"}, "lumped") == "lumped"
                    ? MassMatrix::lumped
                    : MassMatrix::consistent;
  if (c.time.scheme == TimeScheme::forward_euler && c.time.mass == MassMatrix::consistent)
    fem.fail("mass", "forward_euler needs the lumped mass (mass = \"lumped\")");
  const std::string solver = fem.choice("solver", {"cg", "direct", "dense"}, "cg");
  c.time.solver = solver == "cg"       ? LinearSolverKind::cg
                  : solver == "direct" ? LinearSolverKind::direct
                                       : LinearSolverKind::dense;
  c.time.dense_memory_limit = std::size_t(
      fem.number("dense_memory_limit", "B", Range{1.0, 1e12}, double(c.time.dense_memory_limit)));
  c.time.time_step = fem.number("time_step", "s", Range{0.0, 1e3, false, true});
  c.time.cg_tolerance = fem.number("cg_tolerance", "1", Range{1e-16, 1e-2}, 1e-12);
  c.time.cg_max_iterations = int(fem.integer("cg_max_iterations", 1, 1000000, 5000));
  c.time.cuda_graphs = fem.boolean("cuda_graphs", true);
  c.reference_scheme =
      c.time.scheme == TimeScheme::forward_euler ? TimeScheme::crank_nicolson : c.time.scheme;
  if (const auto reference = fem.optional_section("reference")) {
    const std::string name = reference->choice(
        "scheme", {"backward_euler", "crank_nicolson"},
        c.reference_scheme == TimeScheme::backward_euler ? "backward_euler" : "crank_nicolson");
    c.reference_scheme =
        name == "backward_euler" ? TimeScheme::backward_euler : TimeScheme::crank_nicolson;
  }
  c.end_time = fem.number("end_time", "s", Range::non_negative(), 0.0);
  c.max_steps = fem.integer("max_steps", 1, std::int64_t(1) << 50, c.max_steps);
  c.max_steps_per_window =
      fem.integer("max_steps_per_window", 1, std::int64_t(1) << 40, c.max_steps_per_window);
  if (const double steps = c.end_time / c.time.time_step; steps > double(c.max_steps))
    fem.fail("time_step", with_unit(c.time.time_step, "s") + " makes " + count_text(steps) +
                              " steps to fem.end_time = " + with_unit(c.end_time, "s") +
                              ", more than fem.max_steps = " + count_text(double(c.max_steps)));
  // The windows the workpiece will send (its keys, read as sph_solver reads them): a coupled
  // scene states sph.time.max_dt; a scene without it (a test's tool alone) bounds the windows by
  // fem.max_steps_per_window only.
  if (const auto sph = root.optional_section("sph"))
    if (const auto time = sph->optional_section("time"); time && time->has("max_dt")) {
      const double max_dt = time->number("max_dt", "s", Range::positive());
      const double end = time->number("end", "s", Range::positive());
      const auto coupling = root.optional_section("coupling");
      FemConfig::SceneWindows w;
      w.steps = coupling ? coupling->integer("window_steps", 1, 1000000, 1) : 1;
      w.length = double(w.steps) * max_dt;
      w.count = std::max<std::int64_t>(1, std::int64_t(std::llround(end / w.length)));
      c.scene_windows = w;
    }
  c.output_interval = fem.number("output_interval", "s", Range::non_negative(), 0.0);
  c.frame_interval = fem.number("frame_interval", "s", Range::non_negative(), 0.0);

  const auto boundary = fem.optional_section("boundary");
  c.contact_groups = {"rake", "edge", "flank"};
  c.dirichlet_groups = {"top", "back"};
  if (boundary) {
    c.contact_groups = string_list(*boundary, "contact", c.contact_groups);
    c.dirichlet_groups = string_list(*boundary, "dirichlet", c.dirichlet_groups);
    c.dirichlet_temperature =
        boundary->number("dirichlet_temperature", "K", Range::positive(), c.initial_temperature);
    for (const SceneSection& face : boundary->sections("convection")) {
      ConvectionConfig conv;
      conv.groups = string_list(face, "groups", {});
      if (conv.groups.empty()) face.fail("groups", "required list of groups is missing");
      conv.coefficient = face.number("coefficient", "W/(m2 K)", Range::non_negative());
      conv.ambient_temperature = face.number("ambient_temperature", "K", Range::positive());
      c.convection.push_back(conv);
    }
  } else {
    c.dirichlet_temperature = c.initial_temperature;
  }
  for (const SceneSection& contact : fem.sections("prescribed_contact")) {
    PrescribedContactConfig p;
    p.groups = string_list(contact, "groups", {});
    if (p.groups.empty()) contact.fail("groups", "required list of groups is missing");
    p.conductance = contact.number("conductance", "W/(m2 K)", Range::closed(0, 1e12));
    p.workpiece_temperature =
        contact.number("workpiece_temperature", "K", Range::positive(), 300.0);
    p.friction_flux = contact.number("friction_flux", "W/m2", Range::closed(-1e12, 1e12), 0.0);
    c.prescribed_contact.push_back(p);
  }
  // The workpiece's contact conductance (its table; the SPH side checks the rest of it): the
  // forward-Euler bound at the door takes the contact groups in full contact at this hc.
  if (const auto contact = root.optional_section("contact"); contact && contact->has("conductance"))
    c.contact_conductance = contact->number("conductance", "W/(m2 K)", Range::closed(0, 1e12));
  for (const SceneSection& probe : fem.sections("probe")) {
    ProbeConfig p;
    p.name = probe.string("name");
    if (p.name.empty() || p.name.find_first_of(",[]\" ") != std::string::npos)
      probe.fail("name",
                 "probe name must be non-empty, without spaces, commas, brackets or quotes");
    const auto position = probe.numbers("position", "m", Range::any(), 2);
    p.x = position[0];
    p.y = position[1];
    c.probes.push_back(p);
  }
  if (c.side == "reference") apply_reference_settings(c);
  return c;
}

void apply_reference_settings(FemConfig& config) {
  config.reference = true;
  config.backend = "cpu";
  config.time.scheme = config.reference_scheme;
  config.time.mass = MassMatrix::consistent;
  config.time.solver = LinearSolverKind::direct;
}

}  // namespace cosim::fem
