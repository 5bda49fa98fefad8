// The tool's shape from a scene's [tool] table and the points of its rounded edge.
#include "cosim/coupling/tool_shape.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cosim/core/scene.hpp"
#include "cosim/coupling/coupling_keys.hpp"

namespace cosim::coupling {

namespace {

constexpr double degree = std::numbers::pi / 180;

std::array<double, 2> rake_direction(const ToolShape& s) {
  return {-std::sin(s.rake_angle), std::cos(s.rake_angle)};
}
std::array<double, 2> flank_direction(const ToolShape& s) {
  return {-std::cos(s.clearance_angle), std::sin(s.clearance_angle)};
}
double wedge_angle(const ToolShape& s) {
  return std::numbers::pi / 2 - s.rake_angle - s.clearance_angle;
}

// Whether the angle a lies on the arc from `start` counter-clockwise over `sweep`.
bool on_arc(double a, double start, double sweep) {
  const double turn = 2 * std::numbers::pi;
  double d = std::fmod(a - start, turn);
  if (d < 0) d += turn;
  return d <= sweep;
}

}  // namespace

ToolShape read_tool_shape(const SceneSection& tool) {
  ToolShape s;
  namespace k = keys::tool;
  s.rake_angle = tool.number(k::rake_angle) * degree;
  s.clearance_angle = tool.number(k::clearance_angle) * degree;
  s.edge_radius = tool.number(k::edge_radius);
  s.height = tool.number(k::height);
  s.width = tool.number(k::width);
  return s;
}

ToolEdge tool_edge(const ToolShape& s) {
  ToolEdge e;
  const auto rake = rake_direction(s), flank = flank_direction(s);
  const double wedge = wedge_angle(s);
  const double tangent = s.edge_radius / std::tan(wedge / 2);
  std::array<double, 2> bisector{rake[0] + flank[0], rake[1] + flank[1]};
  const double norm = std::hypot(bisector[0], bisector[1]);
  const double centre = s.edge_radius / std::sin(wedge / 2);
  e.centre = {centre * bisector[0] / norm, centre * bisector[1] / norm};
  e.flank_tangent = {tangent * flank[0], tangent * flank[1]};
  e.rake_tangent = {tangent * rake[0], tangent * rake[1]};
  e.arc_start = std::atan2(e.flank_tangent[1] - e.centre[1], e.flank_tangent[0] - e.centre[0]);
  e.arc_sweep = std::numbers::pi - wedge;  // the normal turns from the flank's to the rake's
  return e;
}

std::array<double, 2> lowest_point(const ToolShape& s) {
  const ToolEdge e = tool_edge(s);
  if (s.edge_radius > 0 && on_arc(-std::numbers::pi / 2, e.arc_start, e.arc_sweep))
    return {e.centre[0], e.centre[1] - s.edge_radius};
  // Otherwise the lower of the arc's two ends (the faces rise away from them).
  return e.flank_tangent[1] <= e.rake_tangent[1] ? e.flank_tangent : e.rake_tangent;
}

double foremost_x(const ToolShape& s, double y_low, double y_high) {
  const ToolEdge e = tool_edge(s);
  double best = -1e300;
  auto consider = [&](double x, double y) {
    if (y >= y_low - 1e-15 && y <= y_high + 1e-15) best = std::max(best, x);
  };
  // The arc: its rightmost point where the normal is +x, and both ends.
  if (s.edge_radius > 0 && on_arc(0.0, e.arc_start, e.arc_sweep))
    consider(e.centre[0] + s.edge_radius, e.centre[1]);
  consider(e.flank_tangent[0], e.flank_tangent[1]);
  consider(e.rake_tangent[0], e.rake_tangent[1]);
  // The arc where it crosses the band's edges.
  for (double y : {y_low, y_high}) {
    const double dy = y - e.centre[1];
    if (s.edge_radius > 0 && std::abs(dy) <= s.edge_radius) {
      const double dx = std::sqrt(s.edge_radius * s.edge_radius - dy * dy);
      for (double x : {e.centre[0] + dx, e.centre[0] - dx})
        if (on_arc(std::atan2(dy, x - e.centre[0]), e.arc_start, e.arc_sweep)) consider(x, y);
    }
  }
  // The rake face (a straight line up from rake_tangent) where it crosses the band's edges.
  const auto rake = rake_direction(s);
  for (double y : {y_low, y_high}) {
    const double t = (y - e.rake_tangent[1]) / rake[1];
    if (t >= 0 && t <= s.height) consider(e.rake_tangent[0] + t * rake[0], y);
  }
  return best;
}

}  // namespace cosim::coupling
