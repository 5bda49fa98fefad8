// Geometry and broad phase on each backend against answers found another way: hand-computed
// points, the winding number for inside/outside, and a brute-force closest point over all
// segments; vertices, rays through vertices and along edges, deep penetration, sharp corners,
// an edge radius below the particle spacing, normals around a discretised edge.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "contact_test_support.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/thermal_contact.hpp"
#include "cosim/contact/tool_outline.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"

namespace cosim::contact {
namespace {

using test::closest_point;
using test::polygon;
using test::winding_number;

constexpr double pi = 3.14159265358979323846;

class ToolGeometry : public testing::OnEachBackend {
 protected:
  // The contact points of host points (x, y) (workpiece frame) computed on the backend.
  std::vector<ContactPoint> contacts(const coupling::InterfaceDefinition& definition,
                                     const std::vector<double>& x, const std::vector<double>& y,
                                     double spacing, double thermal_distance,
                                     ToolMotion tool = {}) {
    ContactParameters p;
    p.contact_length = spacing;
    p.thermal_contact_distance = thermal_distance;
    const ContactModel model(backend(), definition, p);
    DeviceArray<double> dx(backend(), std::span<const double>(x)),
        dy(backend(), std::span<const double>(y));
    DeviceArray<ContactPoint> out(backend(), x.size());
    model.find_contacts(dx.data(), dy.data(), x.size(), tool, out.data());
    return out.to_host();
  }
  ContactPoint contact(const coupling::InterfaceDefinition& d, double x, double y, double spacing,
                       double thermal_distance) {
    return contacts(d, {x}, {y}, spacing, thermal_distance)[0];
  }
};

// A 4 x 2 rectangle (units of 10 um), each side cut in 4, so vertices lie along the sides too.
coupling::InterfaceDefinition rectangle() {
  const double u = 1e-5;
  return polygon({{0, 0}, {4 * u, 0}, {4 * u, 2 * u}, {0, 2 * u}}, 4);
}

void expect_normal(const ContactPoint& c, double nx, double ny, const std::string& what) {
  EXPECT_NEAR(c.normal.x, nx, 1e-12) << what;
  EXPECT_NEAR(c.normal.y, ny, 1e-12) << what;
}

TEST_P(ToolGeometry, ClosestPointWeightsAndNormalsMatchHandComputedAnswers) {
  COSIM_SKIP_WITHOUT_GPU();
  const double u = 1e-5, dx = 1e-6;
  const auto d = rectangle();
  // Below the bottom side at x = 1.25 u: segment 1 ((1u, 0) -> (2u, 0)), phi_b = 0.25.
  ContactPoint c = contact(d, 1.25 * u, -0.3 * dx, dx, 0.5 * dx);
  EXPECT_EQ(c.segment, 1);
  EXPECT_FALSE(c.inside);
  EXPECT_NEAR(c.weight_b, 0.25, 1e-12);
  EXPECT_NEAR(c.distance, 0.3 * dx, 1e-18);
  expect_normal(c, 0, -1, "below the bottom");
  EXPECT_EQ(c.thermal_segment, 1);  // within half a spacing, not penetrating
  EXPECT_NEAR(c.thermal_weight_b, 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(c.penetration(), 0.0);
  // Just inside the bottom: penetration 0.2 dx, escape normal still -y.
  c = contact(d, 1.25 * u, 0.2 * dx, dx, 0.5 * dx);
  EXPECT_TRUE(c.inside);
  EXPECT_NEAR(c.penetration(), 0.2 * dx, 1e-18);
  expect_normal(c, 0, -1, "inside near the bottom");
  // Exactly half a spacing below: in thermal contact (the resting two-body case).
  c = contact(d, 2.5 * u, -0.5 * dx, dx, 0.5 * dx);
  EXPECT_EQ(c.thermal_segment, 2);
  // 0.6 dx below: not in thermal contact, but its closest segment is still reported.
  c = contact(d, 2.5 * u, -0.6 * dx, dx, 0.5 * dx);
  EXPECT_EQ(c.thermal_segment, -1);
  EXPECT_EQ(c.segment, 2);
  // Off the lower-left corner, diagonally: closest point the corner, normal along (-1, -1).
  c = contact(d, -0.3 * dx, -0.4 * dx, dx, 0.5 * dx);
  EXPECT_NEAR(c.distance, 0.5 * dx, 1e-18);
  expect_normal(c, -0.6, -0.8, "off the corner");
  // Beyond the search radius: no contact at all.
  c = contact(d, 2 * u, -5 * dx, dx, 0.5 * dx);
  EXPECT_EQ(c.segment, -1);
  EXPECT_EQ(c.thermal_segment, -1);
}

TEST_P(ToolGeometry, ParticlesExactlyOnVerticesHaveNoPenetrationAndTheVertexNormal) {
  COSIM_SKIP_WITHOUT_GPU();
  const double u = 1e-5, dx = 1e-6;
  const auto d = rectangle();
  // Every node: distance 0, so no penetration whatever the parity says; the normal is the
  // vertex normal: the side's normal mid-side, the diagonal at the corners.
  const std::vector<ContactPoint> c = contacts(d, d.node_x, d.node_y, dx, 0.5 * dx);
  for (std::size_t k = 0; k < d.node_count(); ++k) {
    const std::string where = "node " + std::to_string(k);
    EXPECT_EQ(c[k].distance, 0.0) << where;
    EXPECT_EQ(c[k].penetration(), 0.0) << where;
    EXPECT_GE(c[k].thermal_segment, 0) << where;
    const double x = d.node_x[k], y = d.node_y[k];
    const double nx = x == 0 ? -1 : (x == 4 * u ? 1 : 0);
    const double ny = y == 0 ? -1 : (y == 2 * u ? 1 : 0);
    const double length = std::hypot(nx, ny);
    expect_normal(c[k], nx / length, ny / length, where);
  }
}

// Points on horizontal lines through every vertex (so the ray runs through vertices, and along
// the top and bottom sides), left of, inside and right of the tool: inside/outside must equal the
// winding number's answer, distance and weights the brute-force closest point's.
void check_against_reference(const coupling::InterfaceDefinition& d, const std::vector<double>& x,
                             const std::vector<double>& y, const std::vector<ContactPoint>& c,
                             double search_radius) {
  int compared = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto reference = closest_point(d, x[i], y[i]);
    const std::string where = "point (" + std::to_string(x[i]) + ", " + std::to_string(y[i]) + ")";
    if (reference.distance < 1e-15) continue;  // on the boundary: inside is undefined
    const bool inside = winding_number(d, x[i], y[i]) == 1;
    ASSERT_EQ(bool(c[i].inside), inside) << where;
    if (!inside && reference.distance > search_radius) {
      EXPECT_EQ(c[i].segment, -1) << where;
      ++compared;
      continue;
    }
    ASSERT_GE(c[i].segment, 0) << where;
    EXPECT_NEAR(c[i].distance, reference.distance, 1e-12 * (1e-5 + reference.distance)) << where;
    // The library's closest point lies on its segment at the reference's (least) distance; at
    // points equidistant from two parts of the boundary either part is right.
    const auto a = d.segment_nodes[2 * c[i].segment], b = d.segment_nodes[2 * c[i].segment + 1];
    const double px = (1 - c[i].weight_b) * d.node_x[a] + c[i].weight_b * d.node_x[b];
    const double py = (1 - c[i].weight_b) * d.node_y[a] + c[i].weight_b * d.node_y[b];
    EXPECT_NEAR(std::hypot(px - x[i], py - y[i]), reference.distance,
                1e-12 * (1e-5 + reference.distance))
        << where;
    // Normal: unit, and along the shortest way out (inside) or away (outside).
    EXPECT_NEAR(norm(c[i].normal), 1.0, 1e-12) << where;
    const double sign = inside ? 1.0 : -1.0;
    EXPECT_NEAR(c[i].normal.x, sign * (px - x[i]) / reference.distance, 1e-9) << where;
    EXPECT_NEAR(c[i].normal.y, sign * (py - y[i]) / reference.distance, 1e-9) << where;
    ++compared;
  }
  EXPECT_GT(compared, int(0.9 * double(x.size())));  // few points lie on the boundary
}

TEST_P(ToolGeometry, RaysThroughVerticesAndAlongEdgesAgreeWithTheWindingNumber) {
  COSIM_SKIP_WITHOUT_GPU();
  const double u = 1e-5, dx = 1e-6;
  // A tool with a notch: its bottom has a local maximum and two minima at vertex heights shared
  // with other vertices, so rays at those heights pass through several vertices at once.
  const auto d = polygon({{0, 0},
                          {u, 0.5 * u},
                          {2 * u, 0},
                          {3 * u, u},
                          {4 * u, 0},
                          {4 * u, 2 * u},
                          {2 * u, u},
                          {0, 2 * u}},
                         2);
  std::vector<double> x, y;
  for (std::size_t k = 0; k < d.node_count(); ++k)
    for (double fx = -0.3; fx <= 4.3; fx += 0.05) {
      x.push_back(fx * u);
      y.push_back(d.node_y[k]);
    }
  const auto c = contacts(d, x, y, dx, 0.5 * dx);
  check_against_reference(d, x, y, c, dx);
}

TEST_P(ToolGeometry, ParticleDeepInsideTheToolFindsItsWayOut) {
  COSIM_SKIP_WITHOUT_GPU();
  const double mm = 1e-3, dx = 1e-6;
  const auto d = polygon({{0, 0}, {mm, 0}, {mm, mm}, {0, mm}}, 50);
  // 0.3 mm from the left side, far beyond the search radius (dx): the closest segment lies
  // outside the particle's broad-phase cell, yet must be found.
  const ContactPoint c = contact(d, 0.3 * mm, 0.45 * mm, dx, 0.5 * dx);
  EXPECT_TRUE(c.inside);
  EXPECT_NEAR(c.penetration(), 0.3 * mm, 1e-15);
  expect_normal(c, -1, 0, "deep inside");
  EXPECT_GE(c.thermal_segment, 0);  // penetrating through a contact face: thermal contact
  // A cloud across the whole tool and around it.
  std::vector<double> x, y;
  for (double fy = -0.01; fy <= 1.01; fy += 0.0371)
    for (double fx = -0.01; fx <= 1.01; fx += 0.0293) {
      x.push_back(fx * mm);
      y.push_back(fy * mm);
    }
  check_against_reference(d, x, y, contacts(d, x, y, dx, 0.5 * dx), dx);
}

// The corner where the clearance face meets the tool body: a reflex corner (the body's underside
// goes on behind it) and a convex one (the clearance face ends at the back face).
TEST_P(ToolGeometry, SharpCornersOfTheClearanceFaceAgreeWithTheReference) {
  COSIM_SKIP_WITHOUT_GPU();
  const double dx = 2e-6;
  for (double body_length : {100e-6, 0.0}) {
    ToolOutlineSpec spec;
    spec.body_length = body_length;
    const auto d = make_tool_outline(spec);
    const double cx = -spec.clearance_length * std::cos(spec.clearance_angle);
    const double cy = spec.clearance_length * std::sin(spec.clearance_angle);
    std::vector<double> x, y;
    for (double oy = -3 * dx; oy <= 3 * dx; oy += 0.17 * dx)
      for (double ox = -3 * dx; ox <= 3 * dx; ox += 0.13 * dx) {
        x.push_back(cx + ox);
        y.push_back(cy + oy);
      }
    SCOPED_TRACE(body_length > 0 ? "reflex corner" : "convex corner");
    check_against_reference(d, x, y, contacts(d, x, y, dx, 0.5 * dx), dx);
    // Inside a reflex corner, on the bisector of the tool's interior angle, the way out is
    // straight to the corner vertex.
    if (body_length > 0) {
      const double up = pi / 2 - spec.clearance_angle / 2;  // bisector of 180 + alpha
      const double r = 0.3 * dx;
      const ContactPoint c = contact(d, cx + r * std::cos(up), cy + r * std::sin(up), dx, 0.5 * dx);
      EXPECT_TRUE(c.inside);
      EXPECT_NEAR(c.penetration(), r, 1e-15);
      expect_normal(c, -std::cos(up), -std::sin(up), "reflex corner bisector");
    }
  }
}

// An edge radius of a quarter of the spacing: every particle near the edge pairs with exactly one
// segment; its tool temperature from a linear field equals that field at the brute-force closest
// point (the weights are right); the pairing matches the brute-force closest contact segment.
TEST_P(ToolGeometry, EdgeRadiusBelowTheSpacingPairsEachParticleOnce) {
  COSIM_SKIP_WITHOUT_GPU();
  const double dx = 2e-6;
  ToolOutlineSpec spec;
  spec.edge_radius = 0.25 * dx;
  spec.edge_segments = 6;
  const auto d = make_tool_outline(spec);
  std::vector<double> x, y;
  for (int j = -6; j <= 6; ++j)
    for (int i = -6; i <= 6; ++i) {
      x.push_back((i + 0.37) * dx);
      y.push_back((j + 0.21) * dx);
    }
  const double thermal_distance = 0.5 * dx;
  const auto c = contacts(d, x, y, dx, thermal_distance);
  check_against_reference(d, x, y, c, dx);
  auto field = [](double px, double py) { return 300.0 + 2e7 * px - 3e7 * py; };
  int paired = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto reference = closest_point(d, x[i], y[i], true);
    const bool inside = winding_number(d, x[i], y[i]) == 1;
    const bool expect_pair = reference.distance <= thermal_distance || inside;
    ASSERT_EQ(c[i].thermal_segment >= 0, expect_pair) << "particle " << i;
    if (!expect_pair) continue;
    ++paired;
    const auto s = std::size_t(c[i].thermal_segment);
    const auto a = d.segment_nodes[2 * s], b = d.segment_nodes[2 * s + 1];
    const double t_tool = tool_temperature_at(
        c[i].thermal_weight_b, field(d.node_x[a], d.node_y[a]), field(d.node_x[b], d.node_y[b]));
    EXPECT_NEAR(t_tool, field(reference.point_x, reference.point_y), 1e-9) << "particle " << i;
  }
  EXPECT_GT(paired, 5);
}

// Points at a fixed clearance outside the rounded edge, swept around it: the outward normal turns
// smoothly (no jump of a segment's angle from one segment to the next) and stays within half a
// segment angle of the radial direction. Penetrating points turn by at most one segment angle.
TEST_P(ToolGeometry, NormalsTurnContinuouslyAroundTheRoundedEdge) {
  COSIM_SKIP_WITHOUT_GPU();
  ToolOutlineSpec spec;
  spec.edge_radius = 5e-6;
  spec.edge_segments = 12;
  const auto d = make_tool_outline(spec);
  const double wedge = pi / 2 - spec.rake_angle - spec.clearance_angle;
  const double sweep = pi - wedge, segment_angle = sweep / spec.edge_segments;
  // The edge's centre and the angle of its first node, as the outline defines them.
  const double cr = spec.edge_radius / std::sin(wedge / 2);
  const double bis_x = -std::sin(spec.rake_angle) - std::cos(spec.clearance_angle);
  const double bis_y = std::cos(spec.rake_angle) + std::sin(spec.clearance_angle);
  const double centre_x = cr * bis_x / std::hypot(bis_x, bis_y),
               centre_y = cr * bis_y / std::hypot(bis_x, bis_y);
  const double start = std::atan2(d.node_y[0] - centre_y, d.node_x[0] - centre_x);
  const int samples = 4000;
  const double step = sweep / samples;
  for (double offset : {1e-6, -0.2e-6}) {
    std::vector<double> x, y;
    for (int k = 0; k <= samples; ++k) {
      const double angle = start + k * step;
      x.push_back(centre_x + (spec.edge_radius + offset) * std::cos(angle));
      y.push_back(centre_y + (spec.edge_radius + offset) * std::sin(angle));
    }
    const auto c = contacts(d, x, y, 2e-6, 1e-6);
    double largest_turn = 0, largest_deviation = 0;
    for (int k = 0; k <= samples; ++k) {
      ASSERT_GE(c[k].segment, 0);
      const double angle = start + k * step;
      const double radial = std::atan2(c[k].normal.y, c[k].normal.x);
      largest_deviation =
          std::max(largest_deviation, std::abs(std::remainder(radial - angle, 2 * pi)));
      if (k > 0) {
        const double previous = std::atan2(c[k - 1].normal.y, c[k - 1].normal.x);
        largest_turn = std::max(largest_turn, std::abs(std::remainder(radial - previous, 2 * pi)));
      }
    }
    if (offset > 0) {
      SCOPED_TRACE("outside");
      EXPECT_LT(largest_turn, 10 * step);  // smooth: of the order of the sampling step
      EXPECT_LT(largest_deviation, 0.5 * segment_angle + 1e-9);
    } else {
      SCOPED_TRACE("penetrating");
      EXPECT_LE(largest_turn, segment_angle + 1e-9);
      EXPECT_LT(largest_deviation, 0.5 * segment_angle + 1e-9);
    }
  }
}

TEST_P(ToolGeometry, MovingToolShiftsTheContactsWithIt) {
  COSIM_SKIP_WITHOUT_GPU();
  const double u = 1e-5, dx = 1e-6;
  const auto d = rectangle();
  ToolMotion tool;
  tool.position[0] = 3e-4;
  tool.position[1] = -2e-4;
  const auto c = contacts(d, {3e-4 + 1.25 * u}, {-2e-4 + 0.2 * dx}, dx, 0.5 * dx, tool);
  EXPECT_TRUE(c[0].inside);
  EXPECT_EQ(c[0].segment, 1);
  EXPECT_NEAR(c[0].penetration(), 0.2 * dx, 1e-15);
}

TEST_P(ToolGeometry, BadBoundaryDefinitionsAreRejectedNamingTheFault) {
  COSIM_SKIP_WITHOUT_GPU();
  ContactParameters p;
  p.contact_length = 1e-6;
  p.thermal_contact_distance = 5e-7;
  auto message = [&](const coupling::InterfaceDefinition& d) -> std::string {
    try {
      ContactModel model(backend(), d, p);
    } catch (const InputError& error) {
      return error.what();
    }
    return "(accepted)";
  };
  const auto square = polygon({{0, 0}, {1e-5, 0}, {1e-5, 1e-5}, {0, 1e-5}});
  auto clockwise = polygon({{0, 0}, {0, 1e-5}, {1e-5, 1e-5}, {1e-5, 0}});
  EXPECT_NE(message(clockwise).find("counter-clockwise"), std::string::npos) << message(clockwise);
  auto open = square;
  open.segment_nodes.resize(6);
  open.segment_may_contact.resize(3);
  EXPECT_NE(message(open).find("closed"), std::string::npos) << message(open);
  auto out_of_range = square;
  out_of_range.segment_nodes[3] = 7;
  EXPECT_NE(message(out_of_range).find("segment 1"), std::string::npos) << message(out_of_range);
  auto zero_length = square;
  zero_length.node_x[1] = 0;
  zero_length.node_y[1] = 0;
  EXPECT_NE(message(zero_length).find("zero length"), std::string::npos) << message(zero_length);
  auto flags = square;
  flags.segment_may_contact.pop_back();
  EXPECT_NE(message(flags).find("segment_may_contact"), std::string::npos) << message(flags);
  EXPECT_EQ(message(square), "(accepted)");
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(ToolGeometry);

}  // namespace
}  // namespace cosim::contact
