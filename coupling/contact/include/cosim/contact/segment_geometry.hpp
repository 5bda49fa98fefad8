// Geometry of one straight boundary segment on host and device: the closest point of a segment
// with its linear weights, the half-open ray-crossing rule of point-in-polygon tests, normals.
#pragma once

#include <cmath>

#include "cosim/core/host_device.hpp"

namespace cosim::contact {

struct Vec2 {
  double x = 0;
  double y = 0;
};

COSIM_HD inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
COSIM_HD inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
COSIM_HD inline Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
COSIM_HD inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
// z-component of a x b: > 0 when b points to the left of a.
COSIM_HD inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
COSIM_HD inline double norm(Vec2 a) { return sqrt(dot(a, a)); }

// The closest point of segment a -> b to q. t = weight of b (phi_b), 1 - t the weight of a (phi_a);
// the point is phi_a a + phi_b b, which is exactly a at t = 0 and exactly b at t = 1 (so two
// segments sharing a vertex report the same point there, to the bit).
struct SegmentProjection {
  double weight_b = 0;
  Vec2 point;
  double distance_squared = 0;
};

COSIM_HD inline SegmentProjection project_on_segment(Vec2 q, Vec2 a, Vec2 b) {
  const Vec2 d = b - a;
  const double length_squared = dot(d, d);
  double t = length_squared > 0 ? dot(q - a, d) / length_squared : 0.0;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  SegmentProjection p;
  p.weight_b = t;
  p.point = {(1.0 - t) * a.x + t * b.x, (1.0 - t) * a.y + t * b.y};
  const Vec2 r = q - p.point;
  p.distance_squared = dot(r, r);
  return p;
}

// Half-open crossing rule for the ray from q towards +x and the segment a -> b. The segment
// counts when exactly one end lies strictly above q, so a vertex lying on the ray counts once
// for the pair of segments that share it (and twice or never at a local extremum in y, which
// leaves the parity right), and a horizontal segment never counts. The side of q is decided by
// the sign of a cross product (no intersection abscissa is computed, nothing is divided).
COSIM_HD inline bool ray_crosses(Vec2 q, Vec2 a, Vec2 b) {
  const bool a_above = a.y > q.y;
  const bool b_above = b.y > q.y;
  if (a_above == b_above) return false;
  const double side = cross(b - a, q - a);  // > 0: q left of a -> b
  // Going up (b above), the crossing lies right of q when q is left of the segment; going down,
  // when q is right of it.
  return b_above ? side > 0.0 : side < 0.0;
}

// Outward unit normal of a segment of a counter-clockwise boundary (interior on the left).
COSIM_HD inline Vec2 outward_normal(Vec2 a, Vec2 b) {
  const Vec2 d = b - a;
  const double length = norm(d);
  return {d.y / length, -d.x / length};
}

}  // namespace cosim::contact
