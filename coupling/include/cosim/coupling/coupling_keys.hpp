// The scene keys of the tables both sides read ([tool], [contact], [coupling],
// [coupling.channel], [cutting], the top level), declared once; docs/scene_keys.md lists them.
#pragma once

#include <cstdint>

#include "cosim/core/scene_keys.hpp"

namespace cosim::keys {

namespace scene {  // the top level and the launcher's [scene]
inline constexpr StringKey name{"name", "unnamed", "the scene's name in the outputs"};
inline constexpr TableKey table{"scene", Optional{"(none)"},
                                "the launcher's description of the scene (launch/cosim)"};
}  // namespace scene

namespace tool {
inline constexpr TableKey table{"tool", RequiredIf{"a run with a tool (a FEM side or rigid)"},
                                "the cutting tool: its shape, mesh and motion"};
inline constexpr NumberKey rake_angle{"tool.rake_angle", "deg", Range::closed(-45, 45), 0.0,
                                      "gamma, positive: the rake face leans back"};
inline constexpr NumberKey clearance_angle{"tool.clearance_angle", "deg", Range::closed(0, 45),
                                           11.0, "alpha, between the flank and the surface"};
inline constexpr NumberKey edge_radius{"tool.edge_radius", "m", Range::closed(0, 1e-3), 5e-6,
                                       "r of the rounded edge (0: sharp)"};
inline constexpr NumberKey height{"tool.height", "m", Range::closed(1e-5, 1.0), 1e-3,
                                  "length of the rake face from the edge point"};
inline constexpr NumberKey width{"tool.width", "m", Range::closed(1e-5, 1.0), 1e-3,
                                 "length of the flank face from the edge point"};
inline constexpr NumberKey mesh_size_edge{"tool.mesh_size_edge", "m", Range::closed(1e-8, 1e-2),
                                          10e-6, "element size at the cutting edge"};
inline constexpr NumberKey mesh_size_far{"tool.mesh_size_far", "m", Range::closed(1e-8, 1e-1),
                                         100e-6, "element size far from the edge"};
inline constexpr NumberKey mesh_grading{"tool.mesh_grading", "1", Range::closed(0.01, 2.0), 0.25,
                                        "growth of the element size per unit distance"};
inline constexpr StringKey mesh{"tool.mesh", "",
                                "a MSH 4.1 file of the tool instead of its geometry (\"\": mesh "
                                "the geometry)"};
inline constexpr StringKey mesh_cache{"tool.mesh_cache", "",
                                      "folder of generated meshes (\"\": none)"};
inline constexpr NumberKey initial_temperature{"tool.initial_temperature", "K", Range::positive(),
                                               300.0, "the tool's temperature at t = 0"};
inline constexpr NumbersKey initial_position{"tool.initial_position",
                                             "m",
                                             Range::any(),
                                             2,
                                             Optional{"(0, 0)"},
                                             "the tool frame's origin (the edge point) at t = 0"};
inline constexpr NumbersKey velocity{
    "tool.velocity", "m/s", Range::any(), 2, Optional{"at rest"}, "the tool's velocity"};
inline constexpr TableKey material_table{
    "tool.material", RequiredIf{"a FEM side runs it (an empty table: the defaults below)"},
    "the tool's material (defaults: WC/Co, PHYSICS.md)"};
}  // namespace tool

namespace tool_material {
inline constexpr NumberKey density{"tool.material.density", "kg/m3", Range::positive(), 15250,
                                   "rho"};
inline constexpr NumberKey specific_heat{"tool.material.specific_heat", "J/(kg K)",
                                         Range::positive(), 292, "cp"};
inline constexpr NumberKey conductivity{"tool.material.conductivity", "W/(m K)", Range::positive(),
                                        88, "k"};
}  // namespace tool_material

namespace contact {
inline constexpr TableKey table{"contact", RequiredIf{"sph_solver runs with a tool"},
                                "the contact law between the particles and the tool"};
inline constexpr NumberKey penalty_stiffness{"contact.penalty_stiffness", "-",
                                             Range::open_closed(0.0, 1.0), 0.02,
                                             "kappa, the normal penalty"};
inline constexpr NumberKey friction_coefficient{
    "contact.friction_coefficient", "-", Range::closed(0.0, 10.0), 0.35, "mu, Coulomb friction"};
inline constexpr NumberKey friction_heat_fraction{"contact.friction_heat_fraction", "-",
                                                  Range::closed(0.0, 1.0), 1.0,
                                                  "eta, the share of friction work turned into "
                                                  "heat"};
inline constexpr NumberKey friction_heat_to_tool{"contact.friction_heat_to_tool", "-",
                                                 Range::closed(0.0, 1.0), 0.5,
                                                 "beta_fri, the tool's share of the friction heat"};
inline constexpr NumberKey conductance{"contact.conductance", "W/(m2 K)", Range::closed(0.0, 1e12),
                                       0.0, "hc, the contact's heat conductance (0: none)"};
inline constexpr NumberKey thermal_contact_distance{
    "contact.thermal_contact_distance", "m", Range::non_negative(), Derived{"0.5 sph.dx"},
    "particle-tool pairs within it are in thermal contact"};
inline constexpr ChoiceKey thermal_update{"contact.thermal_update", "exponential|explicit",
                                          "exponential",
                                          "the exchange's update: exact exponential, or forward "
                                          "Euler"};
}  // namespace contact

namespace coupling {
inline constexpr TableKey table{"coupling", Optional{"a rigid tool: windows of one step"},
                                "the coupling of the two solvers"};
inline constexpr ChoiceKey scheme{"coupling.scheme", "serial_explicit|parallel_explicit|subcycling",
                                  "serial_explicit", "the window scheme (docs/coupling.md)"};
inline constexpr IntegerKey window_steps{"coupling.window_steps", 1, 1000000, 1,
                                         "SPH steps per coupling window (a [cutting] scene "
                                         "derives 100)"};
inline constexpr BooleanKey conservative{"coupling.conservative", true,
                                         "the interface's energy books balanced window by window"};
inline constexpr NumberKey max_tool_temperature{
    "coupling.max_tool_temperature", "K", Range{0.0, 1e6, false, true},
    Derived{"twice the scene's highest temperature (the Johnson-Cook melting temperature with "
            "plasticity)"},
    "the hottest tool temperature a partner's reply may hold (docs/protocol.md)"};
inline constexpr TableKey channel_table{"coupling.channel", Optional{"the defaults below"},
                                        "the ZeroMQ channel between the partners"};
}  // namespace coupling

namespace channel {
inline constexpr Range seconds = Range::closed(1e-3, 86400.0);
inline constexpr StringKey endpoint{"coupling.channel.endpoint", "",
                                    "ipc://... or tcp://... (\"\": given by --endpoint)"};
inline constexpr NumberKey connect_deadline{"coupling.channel.connect_deadline", "s", seconds, 10.0,
                                            "for the partner to appear and shake hands"};
inline constexpr NumberKey receive_deadline{"coupling.channel.receive_deadline", "s", seconds, 5.0,
                                            "for every later receive (a [cutting] scene derives "
                                            "one from its size)"};
inline constexpr NumberKey heartbeat_interval{"coupling.channel.heartbeat_interval", "s", seconds,
                                              0.5, "ZeroMQ heartbeats"};
inline constexpr NumberKey heartbeat_timeout{"coupling.channel.heartbeat_timeout", "s", seconds,
                                             2.0, "a silent connection is dropped after it"};
inline constexpr IntegerKey max_message_bytes{"coupling.channel.max_message_bytes", 1024,
                                              std::int64_t(1) << 34, std::int64_t(256) << 20,
                                              "the largest message accepted [B]"};
inline constexpr StringKey curve_secret_key_file{"coupling.channel.curve_secret_key_file",
                                                 Optional{"no CURVE encryption"},
                                                 "this side's CURVE secret key (with the "
                                                 "partner's public key)"};
inline constexpr StringKey curve_partner_public_key_file{
    "coupling.channel.curve_partner_public_key_file", Optional{"no CURVE encryption"},
    "the partner's CURVE public key"};
}  // namespace channel

namespace cutting {
inline constexpr TableKey table{"cutting", Optional{"the low-level keys are the scene's"},
                                "an orthogonal cut, from which the low-level keys are derived "
                                "(docs/cutting.md)"};
inline constexpr NumberKey cutting_speed{
    "cutting.cutting_speed", "m/min", Range::open_closed(0.0, 6e4), required, "the tool's speed"};
inline constexpr NumberKey uncut_chip_thickness{"cutting.uncut_chip_thickness", "m",
                                                Range::open_closed(0.0, 0.01), required,
                                                "the depth of cut h"};
inline constexpr NumberKey workpiece_length{"cutting.workpiece_length", "m",
                                            Range::open_closed(0.0, 1.0), 1.25e-3,
                                            "the workpiece's length asked (whole spacings)"};
inline constexpr NumberKey workpiece_height{
    "cutting.workpiece_height", "m", Range::open_closed(0.0, 1.0),
    Derived{"3 uncut_chip_thickness"}, "the workpiece's height asked"};
inline constexpr NumberKey spacing{"cutting.spacing", "m", Range::open_closed(0.0, 1e-3),
                                   Optional{"give rows (exactly one of spacing and rows)"},
                                   "the particle spacing dx"};
inline constexpr IntegerKey rows{"cutting.rows", 3, 100000,
                                 Optional{"give spacing (exactly one of spacing and rows)"},
                                 "particles across the workpiece's height"};
inline constexpr NumberKey gap{"cutting.gap", "m", Range::closed(0, 1e-2), Derived{"the spacing"},
                               "between the tool and the workpiece at t = 0"};
inline constexpr NumberKey cut_length{"cutting.cut_length", "m", Range::open_closed(0.0, 1.0),
                                      required, "how far the tool cuts"};
inline constexpr NumberKey initial_temperature{
    "cutting.initial_temperature", "K", Range::positive(), 300, "T0 of the workpiece and the tool"};
inline constexpr IntegerKey fem_steps_per_window{"cutting.fem_steps_per_window", 1, 1000000, 1,
                                                 "FEM steps per coupling window"};
inline constexpr NumberKey particle_speed_limit{
    "cutting.particle_speed_limit", "m/s", Range::open_closed(0.0, 1e5),
    Derived{"10 cutting_speed"}, "the particle speed the fixed SPH step allows"};
// SPH steps per window of a cutting scene without coupling.window_steps.
inline constexpr std::int64_t window_steps = 100;
}  // namespace cutting

}  // namespace cosim::keys
