// What a scene asks of the FEM tool solver, read and checked at the door: tool geometry or mesh,
// material, boundary roles of the mesh's groups, time integration, prescribed contact data
// (standalone runs), probes and outputs.
// The keys, their units, ranges and defaults: cosim/coupling/fem_keys.hpp, docs/scene_keys.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cosim/core/scene.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/fem/assembly.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "cosim/fem/tool_mesh.hpp"

namespace cosim::fem {

struct ConvectionConfig {
  std::vector<std::string> groups;
  double coefficient = 0;          // [W/(m2 K)]
  double ambient_temperature = 0;  // [K]
};

struct PrescribedContactConfig {
  std::vector<std::string> groups;
  double conductance = 0;            // [W/(m2 K)]
  double workpiece_temperature = 0;  // [K]
  double friction_flux = 0;          // [W/m2] into the tool
};

struct ProbeConfig {
  std::string name;
  double x = 0, y = 0;  // [m] tool frame
};

struct FemConfig {
  std::string scene_name;
  std::string where;  // scene file, for messages
  ToolGeometry geometry;
  std::string mesh_file;   // a user's mesh; empty: generate from geometry
  std::string mesh_cache;  // generated meshes
  ThermalMaterial material;
  double initial_temperature = 300;  // [K]
  double initial_position[2] = {0, 0};
  double velocity[2] = {0, 0};
  std::string backend = "auto";
  // Which FEM program the launcher starts for this scene: "fem_solver", "reference" (fem_solver
  // as the reference solver) or "fenicsx" (the FEniCSx partner).
  std::string side = "fem_solver";
  bool reference = false;  // the reference settings below were applied
  // The scheme the reference solver uses ([fem.reference] scheme; default: the scene's scheme
  // when it is implicit, else Crank-Nicolson).
  TimeScheme reference_scheme = TimeScheme::crank_nicolson;
  TimeOptions time;
  double end_time = 0;  // [s] standalone run length
  // Step limits ([fem] max_steps, max_steps_per_window): a standalone run of more steps is
  // refused at the door; a partner's window of more steps is a protocol error (exit 3).
  std::int64_t max_steps = *keys::fem::max_steps.fallback;
  std::int64_t max_steps_per_window = *keys::fem::max_steps_per_window.fallback;
  // The coupling windows the scene agrees on, when it states them (sph.time.max_dt present):
  // length coupling.window_steps x sph.time.max_dt, count sph.time.end / length. A partner's
  // window of another length, start time or an index beyond the count is a protocol error.
  struct SceneWindows {
    double length = 0;       // [s]
    std::int64_t count = 0;  // [1]
    std::int64_t steps = 1;  // coupling.window_steps, for messages
  };
  std::optional<SceneWindows> scene_windows;
  // SPH steps of a coupling window (coupling.window_steps; 1 without [coupling]): the windows
  // above, the receive deadline.
  std::int64_t window_steps = 1;
  double output_interval = 0;  // [s] between probes.csv/energy.csv rows (0: every step)
  double frame_interval = 0;   // [s] between .vtu frames (0: first and last only)
  std::vector<std::string> contact_groups, dirichlet_groups;
  double dirichlet_temperature = 300;  // [K]
  std::vector<ConvectionConfig> convection;
  std::vector<PrescribedContactConfig> prescribed_contact;
  // [W/(m2 K)] the contact's conductance hc ([contact] conductance, the workpiece's table) for
  // the forward-Euler bound at the door; 0 when the scene has none.
  double contact_conductance = 0;
  std::vector<ProbeConfig> probes;
};

// Reads the tables above from the scene (every value checked, InputError with file:line).
// A scene with fem.side = "reference" gets the reference settings at once.
FemConfig read_fem_config(const Scene& scene);

// The reference solver (fem_solver --reference, or fem.side = "reference"): CPU, double,
// consistent capacity matrix, the theta scheme config.reference_scheme, Eigen's sparse Cholesky.
// The mesh, material, boundaries, time step and probes stay the scene's.
void apply_reference_settings(FemConfig& config);

}  // namespace cosim::fem
