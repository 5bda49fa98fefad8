// The workpiece's scene keys ([sph] and its sub-tables), declared once: sph_solver reads them,
// a [cutting] scene's derivation reads the physics it needs, docs/scene_keys.md lists them.
#pragma once

#include "cosim/core/scene_keys.hpp"

namespace cosim::keys::sph {

inline constexpr Range fraction_open_closed = Range::open_closed(0.0, 1.0);

inline constexpr TableKey table{"sph", RequiredIf{"sph_solver runs it"},
                                "the workpiece (sph_solver)"};
inline constexpr ChoiceKey precision{"sph.precision", "double|float", "double",
                                     "the particles' floating-point type"};
inline constexpr NumberKey dx{"sph.dx", "m", Range::positive(), required,
                              "lattice spacing of the particles"};
inline constexpr NumberKey h_over_dx{"sph.h_over_dx", "-", Range::closed(1.0, 3.0), 1.5,
                                     "smoothing length h as a multiple of dx"};
inline constexpr NumberKey reference_temperature{
    "sph.reference_temperature", "K", Range::positive(), 300,
    "T0, the reference of the thermal energy (and a cutting scene's initial temperature)"};
inline constexpr IntegerKey max_particles{
    "sph.max_particles", 1, std::int64_t(1) << 31, 20000000,
    "the most particles the bodies may make (about 1.6 kB each on the device)"};
inline constexpr TableKey body{"sph.body[]", required,
                               "the bodies of particles on the lattice (at least one)"};
inline constexpr TableKey boundary{
    "sph.boundary[]", Optional{"no boundary conditions"},
    "prescribed velocity and/or temperature of a region's particles"};
inline constexpr TableKey probe{"sph.probe[]", Optional{"no probes"},
                                "a particle followed from t = 0, one field written over time"};

namespace time {
inline constexpr TableKey table{"sph.time", required, "the time stepping"};
inline constexpr NumberKey end{"sph.time.end", "s", Range::positive(), required, "end of the run"};
inline constexpr IntegerKey max_steps{"sph.time.max_steps", 1, std::int64_t(1) << 40, 100000000,
                                      "the most steps a run may take (refused at the door)"};
inline constexpr NumberKey cfl{"sph.time.cfl", "-", fraction_open_closed, 0.3,
                               "dt = cfl h / (c0 + max|v|)"};
inline constexpr NumberKey thermal_safety{"sph.time.thermal_safety", "-", fraction_open_closed, 1.0,
                                          "dt <= thermal_safety 0.25 dx^2 rho cp / k"};
inline constexpr NumberKey max_dt{"sph.time.max_dt", "s", Range::positive(), 1e300,
                                  "an upper bound of dt (a coupled run's fixed step)"};
inline constexpr IntegerKey check_interval{
    "sph.time.check_interval", 1, 1000, 10,
    "steps between the host's checks of dt and the neighbour lists (one device sync)"};
}  // namespace time

namespace domain {
inline constexpr TableKey table{"sph.domain", required,
                                "the neighbour grid's extent; leaving it is an error or a removal"};
inline constexpr NumbersKey min{"sph.domain.min",          "m", Range::any(), 2, required,
                                "lower left corner (x, y)"};
inline constexpr NumbersKey max{"sph.domain.max",           "m", Range::any(), 2, required,
                                "upper right corner (x, y)"};
inline constexpr ChoiceKey on_leaving{"sph.domain.on_leaving", "error|remove", "error",
                                      "a particle that leaves the domain: an error, or removed "
                                      "and counted"};
inline constexpr NumberKey skin_over_dx{"sph.domain.skin_over_dx", "-", Range::closed(0.01, 2.0),
                                        0.3, "the Verlet skin as a multiple of dx"};
}  // namespace domain

namespace material {
inline constexpr TableKey table{"sph.material", required,
                                "the workpiece's material (defaults: Ti6Al4V, PHYSICS.md)"};
inline constexpr NumberKey density{"sph.material.density", "kg/m3", Range::positive(), 4430,
                                   "rho0, the reference density"};
inline constexpr NumberKey youngs_modulus{"sph.material.youngs_modulus", "Pa", Range::positive(),
                                          110e9, "E, Young's modulus"};
inline constexpr NumberKey poisson_ratio{"sph.material.poisson_ratio", "-", Range::open(-1, 0.5),
                                         0.35, "nu, Poisson's ratio"};
inline constexpr NumberKey specific_heat{"sph.material.specific_heat", "J/(kg K)",
                                         Range::positive(), 526, "cp, the specific heat"};
inline constexpr NumberKey conductivity{"sph.material.conductivity", "W/(m K)",
                                        Range::non_negative(), 6.8, "k, the thermal conductivity"};
}  // namespace material

namespace mechanics {
inline constexpr TableKey table{"sph.mechanics", Optional{"no momentum: the particles stay put"},
                                "momentum, continuity and the linear equation of state"};
inline constexpr BooleanKey deviatoric_stress{"sph.mechanics.deviatoric_stress", true,
                                              "the hypoelastic Jaumann deviatoric stress"};
inline constexpr NumbersKey body_force{
    "sph.mechanics.body_force",  "m/s2", Range::any(), 2, Optional{"no body force"},
    "a body force per unit mass"};
}  // namespace mechanics

namespace plasticity {
inline constexpr TableKey table{"sph.plasticity", Optional{"elastic"},
                                "Johnson-Cook plasticity (needs deviatoric_stress)"};
inline constexpr NumberKey A{"sph.plasticity.A", "Pa", Range::positive(), 852e6,
                             "initial yield stress"};
inline constexpr NumberKey B{"sph.plasticity.B", "Pa", Range::non_negative(), 338e6,
                             "hardening modulus"};
inline constexpr NumberKey C{"sph.plasticity.C", "-", Range::non_negative(), 0.02754,
                             "strain-rate sensitivity"};
inline constexpr NumberKey m{"sph.plasticity.m", "-", Range::positive(), 0.5961,
                             "exponent of the temperature term"};
inline constexpr NumberKey n{"sph.plasticity.n", "-", Range::positive(), 0.148,
                             "exponent of the strain term"};
inline constexpr NumberKey reference_temperature{"sph.plasticity.reference_temperature", "K",
                                                 Range::positive(), 300, "Tr"};
inline constexpr NumberKey melting_temperature{"sph.plasticity.melting_temperature", "K",
                                               Range::positive(), 1836,
                                               "Tm (above reference_temperature)"};
inline constexpr NumberKey reference_strain_rate{"sph.plasticity.reference_strain_rate", "1/s",
                                                 Range::positive(), 1, "eps0_dot"};
inline constexpr NumberKey taylor_quinney{"sph.plasticity.taylor_quinney", "-", Range::closed(0, 1),
                                          Optional{"no plastic heat"},
                                          "the share of plastic work turned into heat"};
}  // namespace plasticity

namespace heat_conduction {
inline constexpr TableKey table{"sph.heat_conduction", Optional{"no conduction"},
                                "Brookshaw's conduction Laplacian (needs conductivity > 0)"};
inline constexpr BooleanKey enabled{"sph.heat_conduction.enabled", true, "conduction on"};
}  // namespace heat_conduction

namespace artificial_viscosity {
inline constexpr TableKey table{"sph.artificial_viscosity", Optional{"none"},
                                "Monaghan's artificial viscosity (needs [sph.mechanics])"};
inline constexpr NumberKey alpha{"sph.artificial_viscosity.alpha", "-", Range::non_negative(), 1.0,
                                 "the linear term's factor"};
inline constexpr NumberKey beta{"sph.artificial_viscosity.beta", "-", Range::non_negative(), 1.0,
                                "the quadratic term's factor"};
}  // namespace artificial_viscosity

namespace artificial_stress {
inline constexpr TableKey table{"sph.artificial_stress", Optional{"none"},
                                "Monaghan's artificial stress against tensile instability "
                                "(needs [sph.mechanics])"};
inline constexpr BooleanKey enabled{"sph.artificial_stress.enabled", true, "artificial stress on"};
inline constexpr NumberKey epsilon{"sph.artificial_stress.epsilon", "-", Range::non_negative(), 0.3,
                                   "its strength"};
inline constexpr IntegerKey exponent{"sph.artificial_stress.exponent", 1, 8, 4,
                                     "the exponent of the kernel ratio"};
}  // namespace artificial_stress

namespace xsph {
inline constexpr TableKey table{"sph.xsph", Optional{"none"},
                                "XSPH position correction (needs [sph.mechanics])"};
inline constexpr NumberKey epsilon{"sph.xsph.epsilon", "-", Range::closed(0, 1), 0.5,
                                   "the share of the mean relative velocity in the positions"};
inline constexpr NumberKey velocity_filter{"sph.xsph.velocity_filter", "-", Range::closed(0, 0.5),
                                           0.0,
                                           "the share added to the velocities every step (0: "
                                           "positions only), docs/sph.md"};
}  // namespace xsph

namespace output {
inline constexpr TableKey table{"sph.output",
                                Optional{"rows every check_interval steps, frames "
                                         "first and last"},
                                "what the run writes and how often"};
inline constexpr NumberKey interval{"sph.output.interval", "s", Range::non_negative(), 0,
                                    "between probe and energy rows (0: every check_interval "
                                    "steps)"};
inline constexpr NumberKey frame_interval{"sph.output.frame_interval", "s", Range::non_negative(),
                                          0, "between VTU frames (0: first and last only)"};
}  // namespace output

// [[sph.body]]
namespace body_keys {
inline constexpr ChoiceKey shape{"sph.body[].shape", "rectangle|ring", required,
                                 "a rectangle (min, max) or a ring (center, radii)"};
inline constexpr NumbersKey min{"sph.body[].min",
                                "m",
                                Range::any(),
                                2,
                                RequiredIf{"shape = \"rectangle\""},
                                "a rectangle's lower left corner"};
inline constexpr NumbersKey max{"sph.body[].max",
                                "m",
                                Range::any(),
                                2,
                                RequiredIf{"shape = \"rectangle\""},
                                "a rectangle's upper right corner"};
inline constexpr NumbersKey center{
    "sph.body[].center", "m", Range::any(), 2, RequiredIf{"shape = \"ring\""}, "a ring's centre"};
inline constexpr NumberKey inner_radius{"sph.body[].inner_radius", "m", Range::non_negative(),
                                        RequiredIf{"shape = \"ring\""}, "a ring's inner radius"};
inline constexpr NumberKey outer_radius{"sph.body[].outer_radius", "m", Range::positive(),
                                        RequiredIf{"shape = \"ring\""},
                                        "a ring's outer radius (above inner_radius)"};
inline constexpr NumbersKey velocity{"sph.body[].velocity", "m/s",
                                     Range::any(),          2,
                                     Optional{"at rest"},   "v0 of the initial v = v0 + G x"};
inline constexpr NumbersKey velocity_gradient{"sph.body[].velocity_gradient",
                                              "1/s",
                                              Range::any(),
                                              4,
                                              Optional{"G = 0"},
                                              "G of the initial v = v0 + G x: Gxx, Gxy, Gyx, Gyy"};
inline constexpr NumberKey temperature{"sph.body[].temperature", "K", Range::positive(), 300,
                                       "the initial temperature"};
}  // namespace body_keys

// [[sph.boundary]]
namespace boundary_keys {
inline constexpr TableKey region{"sph.boundary[].region", required,
                                 "the region whose particles (at t = 0) it holds"};
inline constexpr NumbersKey region_min{"sph.boundary[].region.min", "m", Range::any(), 2, required,
                                       "lower left corner"};
inline constexpr NumbersKey region_max{"sph.boundary[].region.max", "m", Range::any(), 2, required,
                                       "upper right corner"};
inline constexpr BooleanKey region_outside{"sph.boundary[].region.outside", false,
                                           "select the particles outside the rectangle"};
inline constexpr ChoiceKey velocity_kind{"sph.boundary[].velocity_kind", "free|fixed|prescribed",
                                         "free",
                                         "the particles' velocity: free, zero, or v0 + G x"};
inline constexpr NumbersKey velocity{"sph.boundary[].velocity", "m/s",           Range::any(), 2,
                                     Optional{"v0 = 0"},        "prescribed: v0"};
inline constexpr NumbersKey velocity_gradient{
    "sph.boundary[].velocity_gradient",  "1/s", Range::any(), 4, Optional{"G = 0"},
    "prescribed: G (Gxx, Gxy, Gyx, Gyy)"};
inline constexpr NumberKey temperature{"sph.boundary[].temperature", "K", Range::positive(),
                                       Optional{"the temperature is free"},
                                       "the particles' temperature, held fixed"};
}  // namespace boundary_keys

// [[sph.probe]]
namespace probe_keys {
inline constexpr StringKey name{"sph.probe[].name", required, "the probe's column name"};
inline constexpr NumbersKey position{"sph.probe[].position",
                                     "m",
                                     Range::any(),
                                     2,
                                     required,
                                     "the nearest particle at t = 0 is followed"};
inline constexpr ChoiceKey field{
    "sph.probe[].field",
    "temperature|pressure|stress_xx|stress_yy|stress_xy|stress_zz|von_mises|velocity_x|"
    "velocity_y|plastic_strain|position_x|position_y|density",
    required, "the field written"};
}  // namespace probe_keys

}  // namespace cosim::keys::sph
