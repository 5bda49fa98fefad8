// The defaults that more than one reader of a scene needs (PHYSICS.md sections 2 and 3): the two
// materials and the SPH step's stability factors, declared once for every solver and derivation.
#pragma once

namespace cosim::coupling::defaults {

// Ti6Al4V, the workpiece (PHYSICS.md table of section 2).
inline constexpr double workpiece_density = 4430;          // [kg/m3]
inline constexpr double workpiece_youngs_modulus = 110e9;  // [Pa]
inline constexpr double workpiece_poisson_ratio = 0.35;    // [1]
inline constexpr double workpiece_specific_heat = 526;     // [J/(kg K)]
inline constexpr double workpiece_conductivity = 6.8;      // [W/(m K)]

// WC/Co, the tool.
inline constexpr double tool_density = 15250;      // [kg/m3]
inline constexpr double tool_specific_heat = 292;  // [J/(kg K)]
inline constexpr double tool_conductivity = 88;    // [W/(m K)]

// The SPH step: h = h_over_dx dx, dt = cfl h / (c0 + max|v|), dt <= thermal_safety 0.25 dx^2
// rho cp / k, and no particle crosses half the Verlet skin (skin_over_dx dx) in two steps.
inline constexpr double h_over_dx = 1.5;
inline constexpr double cfl = 0.3;
inline constexpr double thermal_safety = 1.0;
inline constexpr double skin_over_dx = 0.3;

inline constexpr double temperature = 300;  // [K] T0, the initial and far-field temperature

}  // namespace cosim::coupling::defaults
