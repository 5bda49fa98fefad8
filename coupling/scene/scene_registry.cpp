// The registry of the declared scene keys (sph_keys.hpp, fem_keys.hpp, coupling_keys.hpp), table
// by table, and the reference printed from it (--print-keys, docs/scene_keys.md).
#include "cosim/coupling/scene_registry.hpp"

#include <cstdio>

#include "cosim/core/errors.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/coupling/sph_keys.hpp"

namespace cosim::keys {

namespace {

using Readers = std::vector<std::string>;
const Readers sph_only{"sph_solver"};
const Readers fem_sides{"fem_solver", "fenicsx"};

std::vector<KeyTable> make_registry() {
  namespace s = keys::sph;
  namespace f = keys::fem;
  std::vector<KeyTable> t;
  t.push_back({"",
               "The scene's top level: its name and its tables.",
               {"sph_solver", "fem_solver", "fenicsx"},
               {info(scene::name), info(scene::table), info(cutting::table), info(s::table),
                info(tool::table), info(contact::table), info(coupling::table), info(f::table)}});
  t.push_back({"scene",
               "The launcher's; its keys (description, and any other) are not checked by the "
               "solvers.",
               {"launch/cosim"},
               {}});
  t.push_back({"cutting",
               "An orthogonal cut: the solvers derive [sph] dx, time, domain, bodies and "
               "boundaries, the tool's placement and motion, coupling.window_steps and "
               "fem.time_step from it (docs/cutting.md); a derived key the scene also gives must "
               "hold the same value.",
               {"sph_solver", "fem_solver"},
               {info(cutting::cutting_speed), info(cutting::uncut_chip_thickness),
                info(cutting::workpiece_length), info(cutting::workpiece_height),
                info(cutting::spacing), info(cutting::rows), info(cutting::gap),
                info(cutting::cut_length), info(cutting::initial_temperature),
                info(cutting::fem_steps_per_window), info(cutting::particle_speed_limit)}});
  t.push_back({"sph",
               "The workpiece: a 2D plane-strain thermo-mechanical SPH; a module is on where its "
               "table is present.",
               sph_only,
               {info(s::precision), info(s::dx), info(s::h_over_dx), info(s::reference_temperature),
                info(s::max_particles), info(s::time::table), info(s::domain::table),
                info(s::material::table), info(s::mechanics::table), info(s::plasticity::table),
                info(s::heat_conduction::table), info(s::artificial_viscosity::table),
                info(s::artificial_stress::table), info(s::xsph::table), info(s::output::table),
                info(s::body), info(s::boundary), info(s::probe)}});
  t.push_back(
      {"sph.time",
       "The time step and the run's length.",
       sph_only,
       {info(s::time::end), info(s::time::max_steps), info(s::time::cfl),
        info(s::time::thermal_safety), info(s::time::max_dt), info(s::time::check_interval)}});
  t.push_back({"sph.domain",
               "The neighbour grid.",
               sph_only,
               {info(s::domain::min), info(s::domain::max), info(s::domain::on_leaving),
                info(s::domain::skin_over_dx)}});
  t.push_back({"sph.material",
               "The workpiece's material.",
               sph_only,
               {info(s::material::density), info(s::material::youngs_modulus),
                info(s::material::poisson_ratio), info(s::material::specific_heat),
                info(s::material::conductivity)}});
  t.push_back({"sph.mechanics",
               "Momentum, continuity, the equation of state.",
               sph_only,
               {info(s::mechanics::deviatoric_stress), info(s::mechanics::body_force)}});
  t.push_back(
      {"sph.plasticity",
       "Johnson-Cook: sigma_y = (A + B epsp^n) (1 + C ln(rate / rate0)) (1 - That^m).",
       sph_only,
       {info(s::plasticity::A), info(s::plasticity::B), info(s::plasticity::C),
        info(s::plasticity::m), info(s::plasticity::n), info(s::plasticity::reference_temperature),
        info(s::plasticity::melting_temperature), info(s::plasticity::reference_strain_rate),
        info(s::plasticity::taylor_quinney)}});
  t.push_back({"sph.heat_conduction",
               "Conduction in the workpiece.",
               sph_only,
               {info(s::heat_conduction::enabled)}});
  t.push_back({"sph.artificial_viscosity",
               "Monaghan's artificial viscosity.",
               sph_only,
               {info(s::artificial_viscosity::alpha), info(s::artificial_viscosity::beta)}});
  t.push_back({"sph.artificial_stress",
               "Monaghan's artificial stress.",
               sph_only,
               {info(s::artificial_stress::enabled), info(s::artificial_stress::epsilon),
                info(s::artificial_stress::exponent)}});
  t.push_back(
      {"sph.xsph", "XSPH.", sph_only, {info(s::xsph::epsilon), info(s::xsph::velocity_filter)}});
  t.push_back({"sph.output",
               "The run's rows and frames.",
               sph_only,
               {info(s::output::interval), info(s::output::frame_interval)}});
  t.push_back({"sph.body[]",
               "One body of particles ([[sph.body]], at least one).",
               sph_only,
               {info(s::body_keys::shape), info(s::body_keys::min), info(s::body_keys::max),
                info(s::body_keys::center), info(s::body_keys::inner_radius),
                info(s::body_keys::outer_radius), info(s::body_keys::velocity),
                info(s::body_keys::velocity_gradient), info(s::body_keys::temperature)}});
  t.push_back({"sph.boundary[]",
               "One boundary ([[sph.boundary]]): it prescribes the velocity or holds a "
               "temperature, or both.",
               sph_only,
               {info(s::boundary_keys::region), info(s::boundary_keys::region_min),
                info(s::boundary_keys::region_max), info(s::boundary_keys::region_outside),
                info(s::boundary_keys::velocity_kind), info(s::boundary_keys::velocity),
                info(s::boundary_keys::velocity_gradient), info(s::boundary_keys::temperature)}});
  t.push_back(
      {"sph.probe[]",
       "One probe ([[sph.probe]]).",
       sph_only,
       {info(s::probe_keys::name), info(s::probe_keys::position), info(s::probe_keys::field)}});
  t.push_back({"tool",
               "The tool: its shape (or a mesh), motion and initial temperature; a rigid tool "
               "(sph_solver without a partner) reads the shape, motion and temperature.",
               {"sph_solver", "fem_solver", "fenicsx"},
               {info(tool::rake_angle), info(tool::clearance_angle), info(tool::edge_radius),
                info(tool::height), info(tool::width), info(tool::mesh_size_edge),
                info(tool::mesh_size_far), info(tool::mesh_grading), info(tool::mesh),
                info(tool::mesh_cache), info(tool::initial_temperature),
                info(tool::initial_position), info(tool::velocity), info(tool::material_table)}});
  t.push_back({"tool.material",
               "The tool's material.",
               fem_sides,
               {info(tool_material::density), info(tool_material::specific_heat),
                info(tool_material::conductivity)}});
  t.push_back({"contact",
               "The contact law (docs/contact.md).",
               sph_only,
               {info(contact::penalty_stiffness), info(contact::friction_coefficient),
                info(contact::friction_heat_fraction), info(contact::friction_heat_to_tool),
                info(contact::conductance), info(contact::thermal_contact_distance),
                info(contact::thermal_update)}});
  t.push_back({"coupling",
               "The coupling's windows (docs/coupling.md).",
               sph_only,
               {info(coupling::scheme), info(coupling::window_steps), info(coupling::conservative),
                info(coupling::max_tool_temperature), info(coupling::channel_table)}});
  t.push_back(
      {"coupling.channel",
       "The channel (docs/protocol.md).",
       {"sph_solver", "fem_solver", "fenicsx"},
       {info(channel::endpoint), info(channel::connect_deadline), info(channel::receive_deadline),
        info(channel::heartbeat_interval), info(channel::heartbeat_timeout),
        info(channel::max_message_bytes), info(channel::curve_secret_key_file),
        info(channel::curve_partner_public_key_file)}});
  t.push_back({"fem",
               "The tool's transient heat conduction (docs/fem.md).",
               fem_sides,
               {info(f::side), info(f::backend), info(f::scheme), info(f::mass), info(f::solver),
                info(f::dense_memory_limit), info(f::time_step), info(f::cg_tolerance),
                info(f::cg_max_iterations), info(f::cuda_graphs), info(f::end_time),
                info(f::max_steps), info(f::max_steps_per_window), info(f::output_interval),
                info(f::frame_interval), info(f::reference_table), info(f::boundary_table),
                info(f::prescribed_contact), info(f::probe)}});
  t.push_back({"fem.reference",
               "The reference solver (CPU, consistent capacity, direct).",
               {"fem_solver"},
               {info(f::reference_scheme)}});
  t.push_back({"fem.boundary",
               "The mesh groups' boundary conditions.",
               fem_sides,
               {info(f::boundary::contact), info(f::boundary::dirichlet),
                info(f::boundary::dirichlet_temperature), info(f::boundary::convection)}});
  t.push_back({"fem.boundary.convection[]",
               "Convection on groups ([[fem.boundary.convection]]).",
               fem_sides,
               {info(f::boundary::convection_groups), info(f::boundary::convection_coefficient),
                info(f::boundary::convection_ambient_temperature)}});
  t.push_back({"fem.prescribed_contact[]",
               "Contact data of a standalone run ([[fem.prescribed_contact]]; a partner gets its "
               "contact from the workpiece each window).",
               fem_sides,
               {info(f::prescribed::groups), info(f::prescribed::conductance),
                info(f::prescribed::workpiece_temperature), info(f::prescribed::friction_flux)}});
  t.push_back({"fem.probe[]",
               "A temperature probe ([[fem.probe]]).",
               fem_sides,
               {info(f::probe_keys::name), info(f::probe_keys::position)}});
  check_registry(t);
  return t;
}

}  // namespace

const std::vector<KeyTable>& registry() {
  static const std::vector<KeyTable> tables = make_registry();
  return tables;
}

std::string reference_markdown() {
  return "<!-- Generated from the key declarations (coupling/include/cosim/coupling/*_keys.hpp) "
         "by tools/scene-keys-doc (sph_solver --print-keys all); edit those, not this file. -->\n"
         "# Scene keys\n\n"
         "Every key a scene (TOML) may hold, table by table: its kind, unit (SI; `-` or `1`: "
         "none), allowed range, default and meaning. A key not listed here is an error (\"unknown "
         "key\"), with the file and line; `--set dotted.key=value` overrides any of them. An "
         "array of tables (`[[sph.body]]`) is written `sph.body[]`. A default that depends on "
         "other keys says how; \"absent:\" says what leaving the key out means.\n\n"
         "`sph_solver --print-keys markdown` and `fem_solver --print-keys markdown` print the "
         "tables each reads; `--print-keys json` the same as JSON (the FEniCSx partner's "
         "defaults are tested against it).\n\n" +
         markdown(registry());
}

void print_keys_of(std::string_view program, std::string_view format) {
  if (format == "all") {
    const std::string text = reference_markdown();
    std::fwrite(text.data(), 1, text.size(), stdout);
    return;
  }
  if (format != "markdown" && format != "json")
    throw InputError("--print-keys: format '" + std::string(format) +
                     "' is not one of markdown, json, all");
  print_keys(read_by(registry(), program), format);
}

}  // namespace cosim::keys
