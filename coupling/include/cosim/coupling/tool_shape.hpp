// The cutting tool's shape as every reader of a scene takes it from [tool] (rake and clearance
// angles, edge radius, the body's size), and the points of its edge that a cut is placed by.
#pragma once

#include <array>

namespace cosim {
class SceneSection;
}

namespace cosim::coupling {

// Tool frame: the sharp edge point (where the rake and flank faces would meet without the
// rounding) at the origin; the rake face rises from it, leaning back by the rake angle (facing +x,
// the cutting direction); the flank face runs back (-x) rising by the clearance angle; the
// rounded edge is an arc of edge_radius tangent to both faces.
struct ToolShape {
  double rake_angle = 0.0;                 // gamma [rad], positive: the rake face leans back
  double clearance_angle = 0.19198621772;  // alpha [rad] (11 deg)
  double edge_radius = 5e-6;               // r [m]; 0: a sharp edge
  double height = 1e-3;                    // [m] length of the rake face from the edge point
  double width = 1e-3;                     // [m] length of the flank face from the edge point
};

// Reads rake_angle [deg], clearance_angle [deg], edge_radius [m], height [m], width [m] of a
// scene's [tool] table (defaults above; InputError naming file:line for a value out of range).
ToolShape read_tool_shape(const SceneSection& tool);

// The points of the rounded edge, in the tool frame [m].
struct ToolEdge {
  std::array<double, 2> centre{};         // of the edge arc (the origin for a sharp edge)
  std::array<double, 2> flank_tangent{};  // where the arc meets the flank face
  std::array<double, 2> rake_tangent{};   // where the arc meets the rake face
  double arc_start = 0;                   // angle of flank_tangent about the centre [rad]
  double arc_sweep = 0;                   // counter-clockwise sweep to rake_tangent [rad]
};
ToolEdge tool_edge(const ToolShape& shape);

// The lowest point of the tool's outline (tool frame) [m]: on the edge arc for a flank face that
// rises (clearance > 0).
std::array<double, 2> lowest_point(const ToolShape& shape);

// The largest x [m] of the tool's outline (tool frame) between the heights y_low and y_high:
// where the tool first meets material in that band.
double foremost_x(const ToolShape& shape, double y_low, double y_high);

}  // namespace cosim::coupling
