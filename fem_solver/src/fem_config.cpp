// Reading the FEM part of a scene, every value with its unit and range.
#include "cosim/fem/fem_config.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/coupling/sph_keys.hpp"
#include "cosim/coupling/tool_shape.hpp"

namespace cosim::fem {

namespace {

// A comma-separated list of mesh group names ("a, b, c"; the scene API has no arrays of strings).
std::vector<std::string> split_list(std::string_view text_view, const SceneSection& section,
                                    std::string_view key) {
  const std::string text(text_view);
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

// A list key: its declared default where absent (none for a required one).
std::vector<std::string> string_list(const SceneSection& section, const keys::StringKey& decl) {
  const std::string_view key = decl.path.substr(decl.path.find_last_of('.') + 1);
  if (!section.has(decl)) {
    if (decl.fallback.presence == keys::Presence::constant)
      return split_list(*decl.fallback, section, key);
    return {};
  }
  return split_list(section.string(decl), section, key);
}

}  // namespace

FemConfig read_fem_config(const Scene& scene) {
  namespace t = keys::tool;
  namespace k = keys::fem;
  FemConfig c;
  const SceneSection root = scene.root();
  c.scene_name = root.string(keys::scene::name);
  c.where = scene.source_name();
  const SceneSection tool = root.section(t::table);
  ToolGeometry& g = c.geometry;
  const coupling::ToolShape shape = coupling::read_tool_shape(tool);
  g.rake_angle = shape.rake_angle;
  g.clearance_angle = shape.clearance_angle;
  g.edge_radius = shape.edge_radius;
  g.height = shape.height;
  g.width = shape.width;
  g.mesh_size_edge = tool.number(t::mesh_size_edge);
  g.mesh_size_far = tool.number(t::mesh_size_far);
  g.mesh_grading = tool.number(t::mesh_grading);
  c.mesh_file = tool.string(t::mesh);
  c.mesh_cache = tool.string(t::mesh_cache);
  if (c.mesh_file.empty()) check_tool_geometry(g, tool.where());
  c.initial_temperature = tool.number(t::initial_temperature);
  if (tool.has(t::initial_position)) {
    const auto p = tool.numbers(t::initial_position);
    c.initial_position[0] = p[0];
    c.initial_position[1] = p[1];
  }
  if (tool.has(t::velocity)) {
    const auto v = tool.numbers(t::velocity);
    c.velocity[0] = v[0];
    c.velocity[1] = v[1];
  }
  // Required: a tool of unstated material is a scene error, not a silent WC/Co. Its keys default
  // to WC/Co (PHYSICS.md), so `[tool.material]` alone takes that material knowingly.
  if (!tool.has(t::material_table))
    tool.fail("material",
              "the tool's material table [tool.material] is missing (density "
              "[kg/m3], specific_heat [J/(kg K)], conductivity [W/(m K)]; an empty "
              "table takes WC/Co of PHYSICS.md)");
  {
    const SceneSection material = tool.section(t::material_table);
    namespace m = keys::tool_material;
    c.material.density = material.number(m::density);
    c.material.specific_heat = material.number(m::specific_heat);
    c.material.conductivity = material.number(m::conductivity);
  }

  const SceneSection fem = root.section(k::table);
  c.side = fem.choice(k::side);
  c.backend = fem.choice(k::backend);
  const std::string scheme = fem.choice(k::scheme);
  c.time.scheme = scheme == "forward_euler"    ? TimeScheme::forward_euler
                  : scheme == "backward_euler" ? TimeScheme::backward_euler
                                               : TimeScheme::crank_nicolson;
  c.time.mass = fem.choice(k::mass) == "lumped" ? MassMatrix::lumped : MassMatrix::consistent;
  if (c.time.scheme == TimeScheme::forward_euler && c.time.mass == MassMatrix::consistent)
    fem.fail("mass", "forward_euler needs the lumped mass (mass = \"lumped\")");
  const std::string solver = fem.choice(k::solver);
  c.time.solver = solver == "cg"       ? LinearSolverKind::cg
                  : solver == "direct" ? LinearSolverKind::direct
                                       : LinearSolverKind::dense;
  c.time.dense_memory_limit = std::size_t(fem.number(k::dense_memory_limit));
  c.time.time_step = fem.number(k::time_step);
  c.time.cg_tolerance = fem.number(k::cg_tolerance);
  c.time.cg_max_iterations = int(fem.integer(k::cg_max_iterations));
  c.time.cuda_graphs = fem.boolean(k::cuda_graphs);
  c.reference_scheme =
      c.time.scheme == TimeScheme::forward_euler ? TimeScheme::crank_nicolson : c.time.scheme;
  if (const auto reference = fem.optional_section(k::reference_table)) {
    const std::string name = reference->choice(
        k::reference_scheme,
        c.reference_scheme == TimeScheme::backward_euler ? "backward_euler" : "crank_nicolson");
    c.reference_scheme =
        name == "backward_euler" ? TimeScheme::backward_euler : TimeScheme::crank_nicolson;
  }
  c.end_time = fem.number(k::end_time);
  c.max_steps = fem.integer(k::max_steps);
  c.max_steps_per_window = fem.integer(k::max_steps_per_window);
  if (const double steps = c.end_time / c.time.time_step; steps > double(c.max_steps))
    fem.fail("time_step", with_unit(c.time.time_step, "s") + " makes " + count_text(steps) +
                              " steps to fem.end_time = " + with_unit(c.end_time, "s") +
                              ", more than fem.max_steps = " + count_text(double(c.max_steps)));
  // The windows the workpiece will send (its keys, read as sph_solver reads them): a coupled
  // scene states sph.time.max_dt; a scene without it (a test's tool alone) bounds the windows by
  // fem.max_steps_per_window only.
  if (const auto coupling = root.optional_section(keys::coupling::table))
    c.window_steps = coupling->integer(keys::coupling::window_steps);
  if (const auto sph = root.optional_section(keys::sph::table))
    if (const auto time = sph->optional_section(keys::sph::time::table);
        time && time->has(keys::sph::time::max_dt)) {
      const double max_dt = time->number(keys::sph::time::max_dt);
      const double end = time->number(keys::sph::time::end);
      FemConfig::SceneWindows w;
      w.steps = c.window_steps;
      w.length = double(w.steps) * max_dt;
      w.count = std::max<std::int64_t>(1, std::int64_t(std::llround(end / w.length)));
      c.scene_windows = w;
      // The tool's steps in each of these windows, at the door (the run would refuse the first
      // window): a whole number from 1 to fem.max_steps_per_window.
      const double per_window = w.length / c.time.time_step;
      const std::string window =
          "the scene's window of " + with_unit(w.length, "s") +
          " (coupling.window_steps x sph.time.max_dt = " + std::to_string(w.steps) + " x " +
          with_unit(max_dt, "s") + ")";
      if (per_window > double(c.max_steps_per_window))
        fem.fail("time_step", with_unit(c.time.time_step, "s") + " makes " +
                                  count_text(per_window) + " steps in " + window +
                                  ", more than fem.max_steps_per_window = " +
                                  count_text(double(c.max_steps_per_window)));
      if (whole_count(per_window) == 0)
        fem.fail("time_step", with_unit(c.time.time_step, "s") + " does not divide " + window +
                                  " into a whole number of steps (" +
                                  with_unit(per_window, "", 10) + ")");
    }
  c.output_interval = fem.number(k::output_interval);
  c.frame_interval = fem.number(k::frame_interval);

  namespace b = k::boundary;
  const auto boundary = fem.optional_section(k::boundary_table);
  c.contact_groups = split_list(*b::contact.fallback, fem, "boundary");
  c.dirichlet_groups = split_list(*b::dirichlet.fallback, fem, "boundary");
  if (boundary) {
    c.contact_groups = string_list(*boundary, b::contact);
    c.dirichlet_groups = string_list(*boundary, b::dirichlet);
    c.dirichlet_temperature = boundary->number(b::dirichlet_temperature, c.initial_temperature);
    for (const SceneSection& face : boundary->sections(b::convection)) {
      ConvectionConfig conv;
      conv.groups = string_list(face, b::convection_groups);
      if (conv.groups.empty()) face.fail("groups", "required list of groups is missing");
      conv.coefficient = face.number(b::convection_coefficient);
      conv.ambient_temperature = face.number(b::convection_ambient_temperature);
      c.convection.push_back(conv);
    }
  } else {
    c.dirichlet_temperature = c.initial_temperature;
  }
  for (const SceneSection& contact : fem.sections(k::prescribed_contact)) {
    namespace p = k::prescribed;
    PrescribedContactConfig pc;
    pc.groups = string_list(contact, p::groups);
    if (pc.groups.empty()) contact.fail("groups", "required list of groups is missing");
    pc.conductance = contact.number(p::conductance);
    pc.workpiece_temperature = contact.number(p::workpiece_temperature);
    pc.friction_flux = contact.number(p::friction_flux);
    c.prescribed_contact.push_back(pc);
  }
  // The workpiece's contact conductance (its table; the SPH side checks the rest of it): the
  // forward-Euler bound at the door takes the contact groups in full contact at this hc.
  if (const auto contact = root.optional_section(keys::contact::table))
    if (contact->has(keys::contact::conductance))
      c.contact_conductance = contact->number(keys::contact::conductance);
  for (const SceneSection& probe : fem.sections(k::probe)) {
    ProbeConfig p;
    p.name = probe.string(k::probe_keys::name);
    if (p.name.empty() || p.name.find_first_of(",[]\" ") != std::string::npos)
      probe.fail("name",
                 "probe name must be non-empty, without spaces, commas, brackets or quotes");
    const auto position = probe.numbers(k::probe_keys::position);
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
