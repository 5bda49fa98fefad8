// The cutting scene: a [cutting] table in the words of machining (cutting speed, uncut chip
// thickness, workpiece size, particle spacing, gap, cut length) turned into the low-level keys
// both solvers read (the workpiece's particles and fixed rows, the domain, the tool's placement
// and motion, the fixed SPH step, windows and FEM steps, deadlines), alike on both sides.
//
//   [cutting]  cutting_speed [m/min], uncut_chip_thickness [m], cut_length [m],
//              workpiece_length [m] (1.25 mm), workpiece_height [m] (3 h),
//              spacing [m] or rows [1] (particles across the height), gap [m] (one spacing),
//              initial_temperature [K] (300), fem_steps_per_window [1] (1),
//              particle_speed_limit [m/s] (10 x the cutting speed)
//   and [tool] rake_angle, clearance_angle, edge_radius (cosim/coupling/tool_shape.hpp).
//
// docs/cutting.md has the rules (PHYSICS.md section 1) and what each derived key is.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace cosim {
class Scene;
}

namespace cosim::coupling {

struct CuttingPlan {
  double cutting_speed = 0;               // vc [m/s]
  double uncut_chip_thickness = 0;        // h [m]
  double spacing = 0;                     // dx [m]
  std::int64_t rows = 0;                  // particles across the workpiece's height
  std::int64_t columns = 0;               // particles along its length
  double workpiece_length = 0;            // [m] (columns - 1) dx
  double workpiece_height = 0;            // [m] (rows - 1) dx; the uncut surface is at y = this
  double gap = 0;                         // [m] tool's foremost point to the workpiece at t = 0
  double cut_length = 0;                  // [m] tool travel after the gap (whole windows: >= asked)
  double initial_temperature = 0;         // [K] T0 of both bodies and of the held particles
  std::array<double, 2> tool_position{};  // [m] tool-frame origin at t = 0 (workpiece frame)
  double rake_angle = 0;                  // gamma [rad]
  std::array<double, 2> rake_point{};     // [m] where the rake face meets the edge (tool frame)
  double time_step = 0;                   // [s] the fixed SPH step
  double particle_speed_limit = 0;        // [m/s] the fastest particle that step allows
  std::int64_t steps = 0;                 // SPH steps of the run
  std::int64_t window_steps = 0;          // SPH steps per coupling window
  std::int64_t windows = 0;
  std::int64_t fem_steps_per_window = 0;
  double fem_time_step = 0;     // [s]
  double end_time = 0;          // [s]
  double receive_deadline = 0;  // [s] for each side's wait on the other's window
  std::array<double, 2> domain_min{}, domain_max{};  // [m] the SPH neighbour grid
  double memory_estimate = 0;                        // [B] the SPH side's device memory
  std::int64_t particles() const { return rows * columns; }
};

// When the scene has a [cutting] table: reads it (with [tool]'s shape and the SPH's material and
// step factors), writes the derived keys into the scene (Scene::derive) and returns the plan;
// otherwise changes nothing and returns nothing. Call it after the --set overrides and before any
// solver reads its tables. InputError names the key: a value out of range, an impossible cut, or
// a low-level key that the scene sets otherwise than the derivation.
std::optional<CuttingPlan> derive_cutting_scene(Scene& scene);

// The plan in lines for --check and the log, every figure with its unit.
std::string describe(const CuttingPlan& plan);

}  // namespace cosim::coupling
