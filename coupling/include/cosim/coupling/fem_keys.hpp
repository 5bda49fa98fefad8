// The tool solver's scene keys ([fem] and its sub-tables), declared once: fem_solver reads them,
// the FEniCSx partner's defaults are tested against them, docs/scene_keys.md lists them.
#pragma once

#include <cstdint>

#include "cosim/core/scene_keys.hpp"
#include "cosim/coupling/coupling_keys.hpp"

namespace cosim::keys::fem {

inline constexpr TableKey table{"fem", RequiredIf{"a FEM side runs it"},
                                "the tool's heat conduction (fem_solver, the FEniCSx partner)"};
inline constexpr ChoiceKey side{"fem.side", "fem_solver|reference|fenicsx", "fem_solver",
                                "which FEM program the launcher starts"};
inline constexpr ChoiceKey backend{"fem.backend", "cpu|cuda|auto", "auto",
                                   "where fem_solver runs (--backend overrides)"};
inline constexpr ChoiceKey scheme{"fem.scheme", "forward_euler|backward_euler|crank_nicolson",
                                  "forward_euler", "the time scheme"};
inline constexpr ChoiceKey mass{"fem.mass", "lumped|consistent", "lumped",
                                "the capacity matrix (forward_euler: lumped only)"};
inline constexpr ChoiceKey solver{"fem.solver", "cg|direct|dense", "cg",
                                  "the implicit schemes' linear solver"};
inline constexpr NumberKey dense_memory_limit{
    "fem.dense_memory_limit", "B", Range::closed(1.0, 1e12), double(std::int64_t(512) << 20),
    "solver = \"dense\": the most bytes its operator "
    "may take"};
inline constexpr NumberKey time_step{"fem.time_step", "s", Range::open_closed(0.0, 1e3), required,
                                     "the FEM step (a [cutting] scene derives it)"};
inline constexpr NumberKey cg_tolerance{"fem.cg_tolerance", "1", Range::closed(1e-16, 1e-2), 1e-12,
                                        "CG's relative residual"};
inline constexpr IntegerKey cg_max_iterations{"fem.cg_max_iterations", 1, 1000000, 5000,
                                              "CG's most iterations per solve"};
inline constexpr BooleanKey cuda_graphs{"fem.cuda_graphs", true,
                                        "capture repeated GPU work into CUDA graphs"};
inline constexpr NumberKey end_time{"fem.end_time", "s", Range::non_negative(), 0.0,
                                    "a standalone run's length"};
inline constexpr IntegerKey max_steps{"fem.max_steps", 1, std::int64_t(1) << 50, 100000000,
                                      "the most steps of a standalone run (refused at the door)"};
inline constexpr IntegerKey max_steps_per_window{"fem.max_steps_per_window", 1,
                                                 std::int64_t(1) << 40, 100000,
                                                 "the most FEM steps in one coupling window "
                                                 "(more: a protocol error)"};
inline constexpr NumberKey output_interval{"fem.output_interval", "s", Range::non_negative(), 0.0,
                                           "between probes.csv and energy.csv rows (0: every "
                                           "step)"};
inline constexpr NumberKey frame_interval{"fem.frame_interval", "s", Range::non_negative(), 0.0,
                                          "between .vtu frames (0: first and last only)"};
inline constexpr TableKey reference_table{"fem.reference", Optional{"the default below"},
                                          "the reference solver's settings (fem_solver "
                                          "--reference)"};
inline constexpr ChoiceKey reference_scheme{"fem.reference.scheme", "backward_euler|crank_nicolson",
                                            Derived{"fem.scheme if implicit, else crank_nicolson"},
                                            "the reference solver's scheme"};
inline constexpr TableKey boundary_table{"fem.boundary", Optional{"the defaults below"},
                                         "the roles of the tool mesh's boundary groups"};
inline constexpr TableKey prescribed_contact{"fem.prescribed_contact[]",
                                             Optional{"no prescribed contact"},
                                             "a standalone run's contact data on groups"};
inline constexpr TableKey probe{"fem.probe[]", Optional{"no probes"},
                                "a point of the tool whose temperature is written"};

namespace boundary {
inline constexpr StringKey contact{"fem.boundary.contact", "rake, edge, flank",
                                   "the groups in contact with the workpiece (comma-separated)"};
inline constexpr StringKey dirichlet{"fem.boundary.dirichlet", "top, back",
                                     "the groups held at dirichlet_temperature (\"\": none)"};
inline constexpr NumberKey dirichlet_temperature{
    "fem.boundary.dirichlet_temperature", "K", Range::positive(),
    Derived{"tool.initial_temperature"}, "the Dirichlet groups' temperature"};
inline constexpr TableKey convection{"fem.boundary.convection[]", Optional{"no convection"},
                                     "convection to an ambient temperature on groups"};
inline constexpr StringKey convection_groups{"fem.boundary.convection[].groups", required,
                                             "the groups (comma-separated, not empty)"};
inline constexpr NumberKey convection_coefficient{"fem.boundary.convection[].coefficient",
                                                  "W/(m2 K)", Range::non_negative(), required,
                                                  "the heat transfer coefficient"};
inline constexpr NumberKey convection_ambient_temperature{
    "fem.boundary.convection[].ambient_temperature", "K", Range::positive(), required,
    "the ambient temperature"};
}  // namespace boundary

namespace prescribed {
inline constexpr StringKey groups{"fem.prescribed_contact[].groups", required,
                                  "the groups (comma-separated, not empty)"};
inline constexpr NumberKey conductance{"fem.prescribed_contact[].conductance", "W/(m2 K)",
                                       keys::contact::conductance.range, required,
                                       "hc to the workpiece (the range of contact.conductance)"};
inline constexpr NumberKey workpiece_temperature{"fem.prescribed_contact[].workpiece_temperature",
                                                 "K", Range::positive(), 300.0,
                                                 "the workpiece's temperature"};
inline constexpr NumberKey friction_flux{"fem.prescribed_contact[].friction_flux", "W/m2",
                                         Range::closed(-1e12, 1e12), 0.0,
                                         "friction heat into the tool"};
}  // namespace prescribed

namespace probe_keys {
inline constexpr StringKey name{"fem.probe[].name", required,
                                "the probe's name (no spaces, commas, brackets or quotes)"};
inline constexpr NumbersKey position{"fem.probe[].position",       "m", Range::any(), 2, required,
                                     "the point in the tool frame"};
}  // namespace probe_keys

}  // namespace cosim::keys::fem
