// The narrow phase for one particle, on host and device: inside or outside the tool (ray casting
// over the particle's band), the closest segment with its projection point and linear weights,
// the escape/outward normal, and the segment the particle is in thermal contact with; on the GPU
// optionally by a group of lanes that share the segments (cosim::forall_lanes).
#pragma once

#include <cstdint>

#include "cosim/contact/segment_geometry.hpp"
#include "cosim/contact/segment_grid.hpp"
#include "cosim/contact/tool_boundary.hpp"
#include "cosim/core/forall_lanes.hpp"
#include "cosim/core/host_device.hpp"

namespace cosim::contact {

// Below this distance, relative to the segment's length, a point counts as on the boundary: its
// normal is then the segment normal, or the vertex normal when the closest point is a vertex
// (the direction between two points that close is round-off).
inline constexpr double on_boundary_tolerance = 1e-7;
// The thermal contact distance is compared with this relative allowance, so that a particle
// resting at exactly the contact distance (half a spacing) is in contact whatever the round-off.
inline constexpr double thermal_distance_allowance = 1e-9;

struct ContactPoint {
  std::int32_t segment = -1;  // closest boundary segment; -1: outside, none within search radius
  std::uint8_t inside = 0;    // 1: the point is inside the tool (penetration)
  double distance = 0;        // [m] to the closest point of that segment
  double weight_b = 0;        // phi_b of the closest point (phi_a = 1 - phi_b)
  Vec2 normal;                // unit: outward at the closest point; the escape direction inside
  std::int32_t thermal_segment = -1;  // segment in thermal contact, -1: none
  double thermal_weight_b = 0;        // phi_b on the thermal segment
  double thermal_distance = 0;        // [m] to the thermal segment

  COSIM_HD double penetration() const { return inside ? distance : 0.0; }
};

namespace detail {

struct Closest {
  std::int32_t segment = -1;
  SegmentProjection projection;
};

// Keeps the closer of two candidates; equal distances go to the lower segment index, so the
// answer does not depend on the order segments are visited in.
COSIM_HD inline void keep_closer(Closest& best, std::int32_t s, const SegmentProjection& p) {
  if (best.segment < 0 || p.distance_squared < best.projection.distance_squared ||
      (p.distance_squared == best.projection.distance_squared && s < best.segment)) {
    best.segment = s;
    best.projection = p;
  }
}

COSIM_HD inline void visit(const ToolBoundaryView& tool, std::uint32_t s, Vec2 q, Closest& any,
                           Closest& contact) {
  const SegmentProjection p =
      project_on_segment(q, tool.node(tool.node_a(s)), tool.node(tool.node_b(s)));
  keep_closer(any, std::int32_t(s), p);
  if (tool.may_contact[s]) keep_closer(contact, std::int32_t(s), p);
}

// The closest of the group's candidates, the same on every lane (an xor butterfly; the order
// (distance, segment index) is total, so every lane ends with the same minimum, which is the
// one a single lane visiting all the segments finds). On the CPU a group is one lane: no-op.
COSIM_HD inline void keep_closest_of_group(const Lanes& lanes, Closest& best) {
#if defined(__CUDA_ARCH__)
  for (unsigned offset = lanes.size / 2; offset > 0; offset /= 2) {
    Closest other;
    other.segment = __shfl_xor_sync(lanes.mask, best.segment, offset, lanes.size);
    other.projection.distance_squared =
        __shfl_xor_sync(lanes.mask, best.projection.distance_squared, offset, lanes.size);
    other.projection.weight_b =
        __shfl_xor_sync(lanes.mask, best.projection.weight_b, offset, lanes.size);
    other.projection.point.x =
        __shfl_xor_sync(lanes.mask, best.projection.point.x, offset, lanes.size);
    other.projection.point.y =
        __shfl_xor_sync(lanes.mask, best.projection.point.y, offset, lanes.size);
    if (other.segment >= 0) keep_closer(best, other.segment, other.projection);
  }
#else
  (void)lanes;
  (void)best;
#endif
}

// All the tool's segments split across the group (a point deep inside).
COSIM_HD inline void visit_all(const ToolBoundaryView& tool, Vec2 q, const Lanes& lanes,
                               Closest& any, Closest& contact) {
  for (std::uint32_t s = lanes.rank; s < tool.segment_count; s += lanes.size)
    visit(tool, s, q, any, contact);
  keep_closest_of_group(lanes, any);
  keep_closest_of_group(lanes, contact);
}

}  // namespace detail

// The normal at a closest point: the direction between the point and q (outward outside, towards
// the boundary inside: the shortest way out), which turns continuously around a convex vertex;
// on the boundary itself the segment normal, or the vertex normal at a vertex.
COSIM_HD inline Vec2 contact_normal(const ToolBoundaryView& tool, std::int32_t s,
                                    const SegmentProjection& p, Vec2 q, bool inside) {
  const double distance = sqrt(p.distance_squared);
  if (distance > on_boundary_tolerance * tool.segment_length[s]) {
    const Vec2 r = q - p.point;
    const double scale = (inside ? -1.0 : 1.0) / distance;
    return scale * r;
  }
  if (p.weight_b == 0.0) return tool.node_normal(tool.node_a(s));
  if (p.weight_b == 1.0) return tool.node_normal(tool.node_b(s));
  return tool.segment_normal(s);
}

// q in the tool frame. thermal_contact_distance [m] must not exceed the grid's search radius.
// Thermal contact: the closest may-contact segment when it lies within the thermal contact
// distance (penetrating or not); else, for a penetrating point, its closest segment if that one
// may contact. A point with no segment within the search radius and outside the tool gets
// segment -1; one deep inside the tool is resolved over all segments.
// lanes: the group sharing this point's segments (every lane of it calls with the same q and
// gets the same answer, bitwise that of one lane); the default is one lane (the CPU, a plain
// forall).
COSIM_HD inline ContactPoint find_contact(const ToolBoundaryView& tool, const SegmentGridView& grid,
                                          Vec2 q, double thermal_contact_distance,
                                          const Lanes& lanes = Lanes{}) {
  ContactPoint result;
  std::uint32_t cx, cy;
  if (!grid.cell_of(q, cx, cy)) return result;
  const std::uint32_t cell = cy * grid.cells_x + cx;
  detail::Closest any, contact;
  bool inside;
  const std::uint32_t begin = grid.cell_start[cell], end = grid.cell_end[cell];
  if (begin == end) {
    if (!grid.cell_inside[cell]) return result;
    inside = true;
  } else {
    // The cell's segments (closest) and the band's (the ray's crossings) in one loop, so that
    // their chains of dependent loads overlap; each lane takes every size-th of both.
    const std::uint32_t cell_count = end - begin;
    const std::uint32_t band_begin = grid.band_start[cy];
    const std::uint32_t band_count = grid.band_end[cy] - band_begin;
    const std::uint32_t rounds = cell_count > band_count ? cell_count : band_count;
    std::uint32_t crossings = 0;
    for (std::uint32_t r = lanes.rank; r < rounds; r += lanes.size) {
      if (r < cell_count) detail::visit(tool, grid.cell_segments[begin + r], q, any, contact);
      if (r < band_count) {
        const std::uint32_t s = grid.band_segments[band_begin + r];
        if (ray_crosses(q, tool.node(tool.node_a(s)), tool.node(tool.node_b(s)))) ++crossings;
      }
    }
    detail::keep_closest_of_group(lanes, any);
    detail::keep_closest_of_group(lanes, contact);
    // The parity of the crossings: each lane counted its share, the group adds them.
    inside = (lanes.sum(crossings) & 1u) != 0;
  }
  const double radius_squared = grid.search_radius * grid.search_radius;
  if (any.segment < 0 || any.projection.distance_squared > radius_squared) {
    if (!inside) {
      return result;  // nothing within the search radius, outside: no contact
    } else {
      // Deep inside: the closest segment may lie beyond the cell's list; search them all.
      any = detail::Closest{};
      contact = detail::Closest{};
      detail::visit_all(tool, q, lanes, any, contact);
    }
  }
  result.segment = any.segment;
  result.inside = inside ? 1 : 0;
  result.distance = sqrt(any.projection.distance_squared);
  result.weight_b = any.projection.weight_b;
  result.normal = contact_normal(tool, any.segment, any.projection, q, inside);

  const double limit = thermal_contact_distance * (1.0 + thermal_distance_allowance);
  if (contact.segment >= 0 && contact.projection.distance_squared <= limit * limit) {
    result.thermal_segment = contact.segment;
    result.thermal_weight_b = contact.projection.weight_b;
    result.thermal_distance = sqrt(contact.projection.distance_squared);
  } else if (inside && tool.may_contact[any.segment]) {
    result.thermal_segment = any.segment;
    result.thermal_weight_b = any.projection.weight_b;
    result.thermal_distance = result.distance;
  }
  return result;
}

}  // namespace cosim::contact
