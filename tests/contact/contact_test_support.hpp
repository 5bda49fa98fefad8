// Helpers of the contact tests: test polygons, and reference answers computed another way
// (winding number for inside/outside, brute-force closest point) to check the library against.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "cosim/coupling/interface_data.hpp"

namespace cosim::contact::test {

// A closed counter-clockwise polygon through `corners`, each side cut into `pieces` segments;
// every segment may contact.
inline coupling::InterfaceDefinition polygon(const std::vector<std::array<double, 2>>& corners,
                                             int pieces = 1) {
  coupling::InterfaceDefinition d;
  const std::size_t n = corners.size();
  for (std::size_t c = 0; c < n; ++c) {
    const auto& a = corners[c];
    const auto& b = corners[(c + 1) % n];
    for (int k = 0; k < pieces; ++k) {
      const double t = double(k) / pieces;
      d.node_ids.push_back(std::uint32_t(d.node_x.size()));
      d.node_x.push_back(a[0] + t * (b[0] - a[0]));
      d.node_y.push_back(a[1] + t * (b[1] - a[1]));
    }
  }
  const auto nodes = std::uint32_t(d.node_x.size());
  for (std::uint32_t k = 0; k < nodes; ++k) {
    d.segment_nodes.push_back(k);
    d.segment_nodes.push_back((k + 1) % nodes);
    d.segment_may_contact.push_back(1);
  }
  return d;
}

// Winding number of the polygon around (x, y), by summing the angles its segments subtend: 1
// inside a counter-clockwise polygon, 0 outside (undefined on the boundary).
inline int winding_number(const coupling::InterfaceDefinition& d, double x, double y) {
  double total = 0;
  for (std::size_t s = 0; s < d.segment_count(); ++s) {
    const auto a = d.segment_nodes[2 * s], b = d.segment_nodes[2 * s + 1];
    const double ax = d.node_x[a] - x, ay = d.node_y[a] - y;
    const double bx = d.node_x[b] - x, by = d.node_y[b] - y;
    total += std::atan2(ax * by - ay * bx, ax * bx + ay * by);
  }
  return int(std::lround(total / (2 * 3.14159265358979323846)));
}

struct ReferenceClosest {
  std::size_t segment = 0;
  double distance = std::numeric_limits<double>::infinity();
  double point_x = 0, point_y = 0;
  double weight_b = 0;
};

// The closest point over all segments (only those that may contact, if asked), minimising the
// distance along each segment in closed form; ties go to the lower segment index.
inline ReferenceClosest closest_point(const coupling::InterfaceDefinition& d, double x, double y,
                                      bool contact_only = false) {
  ReferenceClosest best;
  for (std::size_t s = 0; s < d.segment_count(); ++s) {
    if (contact_only && !d.segment_may_contact[s]) continue;
    const auto a = d.segment_nodes[2 * s], b = d.segment_nodes[2 * s + 1];
    const double ex = d.node_x[b] - d.node_x[a], ey = d.node_y[b] - d.node_y[a];
    double t = ((x - d.node_x[a]) * ex + (y - d.node_y[a]) * ey) / (ex * ex + ey * ey);
    t = std::clamp(t, 0.0, 1.0);
    const double px = d.node_x[a] + t * ex, py = d.node_y[a] + t * ey;
    const double distance = std::hypot(x - px, y - py);
    if (distance < best.distance) best = {s, distance, px, py, t};
  }
  return best;
}

}  // namespace cosim::contact::test
