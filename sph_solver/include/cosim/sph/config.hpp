// The SPH solver's configuration as read from a scene's [sph] table, every value checked at the
// door with its unit; a module whose table is absent is off and costs nothing.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cosim/core/scene.hpp"
#include "cosim/coupling/sph_keys.hpp"
#include "cosim/sph/johnson_cook.hpp"

namespace cosim::sph {

// The defaults of the members that are scene keys are the keys' (cosim/coupling/sph_keys.hpp).
struct Material {
  double density = *keys::sph::material::density.fallback;                // rho0 [kg/m3]
  double youngs_modulus = *keys::sph::material::youngs_modulus.fallback;  // E [Pa]
  double poisson_ratio = *keys::sph::material::poisson_ratio.fallback;    // nu [-]
  double specific_heat = *keys::sph::material::specific_heat.fallback;    // cp [J/(kg K)]
  double conductivity = *keys::sph::material::conductivity.fallback;      // k [W/(m K)]
  double bulk_modulus() const { return youngs_modulus / (3 * (1 - 2 * poisson_ratio)); }
  double shear_modulus() const { return youngs_modulus / (2 * (1 + poisson_ratio)); }
  double sound_speed() const;  // c0 = sqrt(K / rho0) [m/s]
};

// Physics terms; each is on only where the scene has its table.
struct Modules {
  bool mechanics = false;          // momentum, continuity, linear EOS
  bool deviatoric_stress = false;  // hypoelastic Jaumann stress (needs mechanics)
  bool plasticity = false;         // Johnson-Cook radial return (needs deviatoric_stress)
  bool plastic_heat = false;       // Taylor-Quinney heat (needs plasticity and temperature)
  bool heat_conduction = false;    // Brookshaw Laplacian
  bool artificial_viscosity = false;
  bool artificial_stress = false;
  bool xsph = false;
  bool body_force = false;
  bool temperature() const { return heat_conduction || plastic_heat || plasticity; }
};

struct Numerics {
  double cfl = *keys::sph::time::cfl.fallback;  // dt = cfl h / (c0 + max|v|)
  double thermal_safety =
      *keys::sph::time::thermal_safety.fallback;      // dt <= it 0.25 dx^2 rho cp / k
  double max_dt = *keys::sph::time::max_dt.fallback;  // [s] an upper bound from the scene
  // Steps between dt / neighbour-list checks (one device sync).
  int dt_interval = int(*keys::sph::time::check_interval.fallback);
  double skin_over_dx = *keys::sph::domain::skin_over_dx.fallback;  // Verlet skin / dx
  // GPU threads per particle in the neighbour loops (a power of two up to 32; 0: chosen from the
  // particle count so that small problems still fill the GPU). The CPU always uses one.
  int lanes_per_particle = 0;
  // How the two neighbour loops compute (not a scene key: bench_sph --variant and tests):
  // "lean" (the shipped loops: division-free pair arithmetic, the next neighbour index loaded
  // ahead) or "reference" (the plain arithmetic and loads the tests compare with); the same
  // results within round-off (docs/sph.md "Loop variants").
  std::string loop_variant = "lean";
  // Whether the loops walk the near lists, the Verlet entries within 2h + near_margin_over_skin
  // x skin (the same sums bitwise, fewer iterations: docs/sph.md), or the whole Verlet list (not
  // a scene key: bench_sph --near-lists and tests).
  bool near_lists = true;
  double near_margin_over_skin = 0.5;
};

// A region of the initial configuration: a rectangle, or its complement.
struct Region {
  std::array<double, 2> min{}, max{};  // [m]
  bool outside = false;                // select the particles outside the rectangle
  bool contains(double x, double y) const {
    const bool in = x >= min[0] && x <= max[0] && y >= min[1] && y <= max[1];
    return in != outside;
  }
};

// A body of particles on a square lattice: a rectangle or a ring (annulus).
struct Body {
  std::string shape;                          // "rectangle" or "ring"
  std::array<double, 2> min{}, max{};         // rectangle [m]: lattice points x = min + i dx <= max
  std::array<double, 2> center{};             // ring [m]
  double inner_radius = 0, outer_radius = 0;  // ring [m]
  std::array<double, 2> velocity{};           // [m/s] initial: v = velocity + G x
  std::array<double, 4> velocity_gradient{};  // G: Gxx, Gxy, Gyx, Gyy [1/s]
  double temperature = *keys::sph::body_keys::temperature.fallback;  // [K] initial
};

// Prescribed velocity v = v0 + G x (fixed particles: v0 = 0, G = 0) and/or fixed temperature
// for the particles of a region at t = 0 (the choice is kept by particle, not by place).
struct Boundary {
  Region region;
  bool prescribe_velocity = false;
  std::array<double, 2> velocity{};           // v0 [m/s]
  std::array<double, 4> velocity_gradient{};  // Gxx, Gxy, Gyx, Gyy [1/s]
  std::optional<double> temperature;          // [K] held fixed
};

struct Probe {
  std::string name;
  std::array<double, 2> position{};  // [m], the nearest particle at t = 0 is followed
  std::string field;                 // see probe_fields()
};
const std::vector<std::string>& probe_fields();

struct Domain {
  std::array<double, 2> min{}, max{};  // [m] the neighbour grid; leaving it is an error
  bool remove_leaving = false;         // or: remove and count particles that leave it
};

struct Output {
  double interval = 0;        // [s] between probe / energy rows (0: every dt_interval steps)
  double frame_interval = 0;  // [s] between VTU frames (0: first and last only)
};

struct Config {
  std::string name;
  std::string precision{*keys::sph::precision.fallback};  // "double" or "float"
  double dx = 0;                                          // [m] lattice spacing
  double h_over_dx = *keys::sph::h_over_dx.fallback;
  double end_time = 0;  // [s]
  std::int64_t max_steps = *keys::sph::time::max_steps.fallback;
  // [1] the most particles the bodies may hold ([sph] max_particles): a scene over it is refused
  // at the door (about 1.6 kB each on the device), not found out by a failed allocation.
  std::int64_t max_particles = *keys::sph::max_particles.fallback;
  // [K] reference for the thermal energy
  double initial_temperature = *keys::sph::reference_temperature.fallback;
  Material material;
  JohnsonCook johnson_cook;
  double taylor_quinney = 0.9;
  double viscosity_alpha = *keys::sph::artificial_viscosity::alpha.fallback;
  double viscosity_beta = *keys::sph::artificial_viscosity::beta.fallback;
  double artificial_stress_epsilon = *keys::sph::artificial_stress::epsilon.fallback;
  int artificial_stress_exponent = int(*keys::sph::artificial_stress::exponent.fallback);
  double xsph_epsilon = *keys::sph::xsph::epsilon.fallback;
  // [sph.xsph] velocity_filter: the share of the XSPH mean relative velocity added to each
  // particle's velocity every step (0: positions only, Monaghan's XSPH), docs/sph.md.
  double xsph_velocity_filter = *keys::sph::xsph::velocity_filter.fallback;
  std::array<double, 2> body_force{};  // [m/s2]
  Modules modules;
  Numerics numerics;
  Domain domain;
  Output output;
  std::vector<Body> bodies;
  std::vector<Boundary> boundaries;
  std::vector<Probe> probes;

  double smoothing_length() const { return h_over_dx * dx; }
};

// A shared copy of a config, made in a host-compiled file (nvcc 13 cannot instantiate the copy of
// these aggregates: std::construct_at fails on Boundary).
std::shared_ptr<const Config> share_config(const Config& config);

// Reads the [sph] table of a scene (and [scene].name); throws InputError naming file:line.
Config read_config(const SceneSection& root);

// The stable time step [s] at the given largest particle speed [m/s] (PHYSICS.md: CFL with
// c0 + max|v|, half the neighbour skin per step, the thermal limit; at most max_dt).
double stable_time_step(const Config& config, double max_speed);

// A run to sph.time.end (the workpiece alone) takes at least end / stable_time_step(0) steps:
// more than max_steps is refused (InputError naming sph.time.end), not run for ever.
void check_run_length(const Config& config, const SceneSection& root);

// How many particles the bodies make (initial_particles: rectangles exactly, rings at most),
// computed without making them.
double body_particle_count(const Config& config);

}  // namespace cosim::sph
