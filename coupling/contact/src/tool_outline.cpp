// Builds the counter-clockwise boundary polygon of a cutting tool with a rounded edge.
#include "cosim/contact/tool_outline.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cosim/contact/segment_geometry.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::contact {

namespace {

struct OutlineBuilder {
  coupling::InterfaceDefinition definition;
  // Appends the node p, joined to the previous node by a segment that may contact or not.
  void add(Vec2 p, bool contact_segment) {
    const auto k = std::uint32_t(definition.node_x.size());
    definition.node_ids.push_back(k);
    definition.node_x.push_back(p.x);
    definition.node_y.push_back(p.y);
    if (k > 0) segment(k - 1, k, contact_segment);
  }
  void segment(std::uint32_t a, std::uint32_t b, bool contact_segment) {
    definition.segment_nodes.push_back(a);
    definition.segment_nodes.push_back(b);
    definition.segment_may_contact.push_back(contact_segment ? 1 : 0);
  }
  // Nodes along from -> to (excluding from, including to) at about `step` apart.
  void add_line(Vec2 from, Vec2 to, double step, bool contact_segment) {
    const int n = std::max(1, int(std::ceil(norm(to - from) / step - 1e-9)));
    for (int i = 1; i <= n; ++i) {
      const double t = double(i) / n;
      add({from.x + t * (to.x - from.x), from.y + t * (to.y - from.y)}, contact_segment);
    }
  }
};

}  // namespace

coupling::InterfaceDefinition make_tool_outline(const ToolOutlineSpec& spec) {
  const double pi = 3.14159265358979323846;
  const double wedge = pi / 2 - spec.rake_angle - spec.clearance_angle;
  if (!(wedge > 0.05 && wedge < pi))
    throw InputError(
        "tool outline: the wedge angle 90 deg - rake - clearance must be in (3 deg, "
        "180 deg), got " +
        with_unit(wedge * 180 / pi, "deg"));
  if (!(spec.edge_radius >= 0) || !(spec.segment_length > 0) || spec.edge_segments < 1 ||
      !(spec.rake_length > 0) || !(spec.clearance_length > 0) || !(spec.body_length >= 0))
    throw InputError("tool outline: lengths must be positive (edge radius and body length >= 0)");
  const Vec2 rake_dir{-std::sin(spec.rake_angle), std::cos(spec.rake_angle)};
  const Vec2 clearance_dir{-std::cos(spec.clearance_angle), std::sin(spec.clearance_angle)};
  // The rounding's tangent points on both faces lie r / tan(wedge / 2) from the sharp tip.
  const double tangent = spec.edge_radius / std::tan(wedge / 2);
  if (tangent >= 0.5 * std::min(spec.rake_length, spec.clearance_length))
    throw InputError("tool outline: the edge radius is too large for the faces' lengths");
  const Vec2 on_clearance = tangent * clearance_dir, on_rake = tangent * rake_dir;
  const Vec2 rake_top = spec.rake_length * rake_dir;
  const Vec2 clearance_end = spec.clearance_length * clearance_dir;

  OutlineBuilder b;
  if (spec.edge_radius > 0) {
    // The edge's centre lies on the bisector, r / sin(wedge / 2) from the tip.
    Vec2 bisector = rake_dir + clearance_dir;
    bisector = (1.0 / norm(bisector)) * bisector;
    const Vec2 centre = (spec.edge_radius / std::sin(wedge / 2)) * bisector;
    const Vec2 from = on_clearance - centre;
    const double start = std::atan2(from.y, from.x);
    const double sweep = pi - wedge;  // the normal turns from the clearance to the rake normal
    for (int i = 0; i <= spec.edge_segments; ++i) {
      const double angle = start + sweep * double(i) / spec.edge_segments;
      b.add({centre.x + spec.edge_radius * std::cos(angle),
             centre.y + spec.edge_radius * std::sin(angle)},
            true);
    }
  } else {
    b.add({0, 0}, true);
  }
  b.add_line(on_rake, rake_top, spec.segment_length, true);
  // The body: top, back face, underside (if any), each split like the faces, never in contact.
  const double back_x = clearance_end.x - spec.body_length;
  const double body_step = 4 * spec.segment_length;
  b.add_line(rake_top, {back_x, rake_top.y}, body_step, false);
  const double bottom_y = clearance_end.y;
  b.add_line({back_x, rake_top.y}, {back_x, bottom_y}, body_step, false);
  if (spec.body_length > 0) b.add_line({back_x, bottom_y}, clearance_end, body_step, false);
  // Back along the clearance face to the edge's first node, closing the loop.
  const Vec2 from = clearance_end;
  const Vec2 edge_start{b.definition.node_x[0], b.definition.node_y[0]};
  const int n = std::max(1, int(std::ceil(norm(edge_start - from) / spec.segment_length - 1e-9)));
  for (int i = 1; i < n; ++i) {
    const double t = double(i) / n;
    b.add({from.x + t * (edge_start.x - from.x), from.y + t * (edge_start.y - from.y)}, true);
  }
  b.segment(std::uint32_t(b.definition.node_x.size() - 1), 0, true);
  return b.definition;
}

}  // namespace cosim::contact
