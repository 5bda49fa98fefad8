// The contact laws point by point, against hand-computed answers: projection and weights, the
// half-open ray rule, tangential velocity, Coulomb friction, the thermal law and its exact update.
#include <gtest/gtest.h>

#include <cmath>

#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/mechanical_contact.hpp"
#include "cosim/contact/segment_geometry.hpp"
#include "cosim/contact/thermal_contact.hpp"

namespace cosim::contact {
namespace {

TEST(SegmentGeometry, ProjectionAndWeightsMatchHandComputedAnswers) {
  // Segment (1, 1) -> (5, 3); the point (2, 4): t = ((1, 3) . (4, 2)) / 20 = 10 / 20 = 0.5.
  const SegmentProjection p = project_on_segment({2, 4}, {1, 1}, {5, 3});
  EXPECT_DOUBLE_EQ(p.weight_b, 0.5);
  EXPECT_DOUBLE_EQ(p.point.x, 3.0);
  EXPECT_DOUBLE_EQ(p.point.y, 2.0);
  EXPECT_DOUBLE_EQ(p.distance_squared, 1.0 + 4.0);
  // Beyond the end b: clamped, the point is b to the bit, weight_b exactly 1.
  const SegmentProjection end = project_on_segment({9, 9}, {0.1, 0.7}, {0.3, 0.9});
  EXPECT_EQ(end.weight_b, 1.0);
  EXPECT_EQ(end.point.x, 0.3);
  EXPECT_EQ(end.point.y, 0.9);
  // Before a: the point is a.
  const SegmentProjection start = project_on_segment({-1, 0}, {0.1, 0.7}, {0.3, 0.9});
  EXPECT_EQ(start.weight_b, 0.0);
  EXPECT_EQ(start.point.x, 0.1);
  EXPECT_EQ(start.point.y, 0.7);
  // A quarter of the way along a horizontal segment.
  const SegmentProjection quarter = project_on_segment({1e-5, -3e-6}, {0, 0}, {4e-5, 0});
  EXPECT_DOUBLE_EQ(quarter.weight_b, 0.25);
  EXPECT_DOUBLE_EQ(std::sqrt(quarter.distance_squared), 3e-6);
}

TEST(SegmentGeometry, HalfOpenRayRuleCountsAVertexOnTheRayOnce) {
  const Vec2 q{0, 1};
  // Two segments through the vertex (2, 1) on the ray, going up: (2, 0) -> (2, 1) -> (3, 2).
  const int through_going_up =
      int(ray_crosses(q, {2, 0}, {2, 1})) + int(ray_crosses(q, {2, 1}, {3, 2}));
  EXPECT_EQ(through_going_up, 1);
  // A local minimum on the ray, (1, 2) -> (2, 1) -> (3, 2): counted twice or never (parity 0).
  const int at_minimum = int(ray_crosses(q, {1, 2}, {2, 1})) + int(ray_crosses(q, {2, 1}, {3, 2}));
  EXPECT_EQ(at_minimum % 2, 0);
  // A local maximum, (1, 0) -> (2, 1) -> (3, 0): never.
  EXPECT_FALSE(ray_crosses(q, {1, 0}, {2, 1}));
  EXPECT_FALSE(ray_crosses(q, {2, 1}, {3, 0}));
  // A horizontal segment lying on the ray never counts.
  EXPECT_FALSE(ray_crosses(q, {2, 1}, {5, 1}));
  // A segment left of q does not count, one right of it does, in either direction.
  EXPECT_FALSE(ray_crosses(q, {-1, 0}, {-1, 2}));
  EXPECT_TRUE(ray_crosses(q, {4, 0}, {4, 2}));
  EXPECT_TRUE(ray_crosses(q, {4, 2}, {4, 0}));
}

TEST(SegmentGeometry, OutwardNormalOfACounterClockwiseBoundary) {
  // Bottom side of a CCW square runs +x: outward is -y.
  const Vec2 n = outward_normal({0, 0}, {2, 0});
  EXPECT_DOUBLE_EQ(n.x, 0.0);
  EXPECT_DOUBLE_EQ(n.y, -1.0);
}

TEST(MechanicalContact, TangentialVelocityIsAVectorProjectionNotPerComponent) {
  // v = (1, 2), n = (0.6, 0.8): v.n = 2.2, v_s = (1 - 1.32, 2 - 1.76) = (-0.32, 0.24). The
  // component-wise mistake of the published codes would give (0.4, 1.2).
  const Vec2 v_s = tangential_part({1, 2}, {0.6, 0.8});
  EXPECT_NEAR(v_s.x, -0.32, 1e-15);
  EXPECT_NEAR(v_s.y, 0.24, 1e-15);
  EXPECT_NEAR(dot(v_s, {0.6, 0.8}), 0.0, 1e-15);
}

TEST(MechanicalContact, PenaltyForceIsKappaMassGapOverDtSquared) {
  const Vec2 f = penalty_force(0.02, 3e-8, 1e-8, 1e-9, {0, 1});
  EXPECT_DOUBLE_EQ(f.x, 0.0);
  EXPECT_DOUBLE_EQ(f.y, 0.02 * 3e-8 * 1e-8 / 1e-18);
}

TEST(MechanicalContact, CoulombTrialForceSticksBelowAndSlipsAtTheLimit) {
  const Vec2 n{0, 1};
  const double mass = 2.0, dt = 0.5, mu = 0.3, normal = 10.0;  // limit 3
  // Stick: f* = f_old - m v_s / dt = (-1, 0) - 4 (0.25, 0) = (-2, 0), |f*| = 2 <= 3.
  FrictionForce f = coulomb_friction({-1, 0}, {0.25, 0}, n, mass, dt, mu, normal);
  EXPECT_FALSE(f.slipping);
  EXPECT_DOUBLE_EQ(f.force.x, -2.0);
  EXPECT_DOUBLE_EQ(f.force.y, 0.0);
  // Slip: f* = (0, 0) - 4 (1, 0) = (-4, 0), scaled back to mu N = 3.
  f = coulomb_friction({0, 0}, {1, 0}, n, mass, dt, mu, normal);
  EXPECT_TRUE(f.slipping);
  EXPECT_DOUBLE_EQ(f.force.x, -3.0);
  // A previous force with a normal part (the normal turned) keeps only its tangential part.
  f = coulomb_friction({-1, 5}, {0, 0}, n, mass, dt, mu, normal);
  EXPECT_DOUBLE_EQ(f.force.x, -1.0);
  EXPECT_DOUBLE_EQ(f.force.y, 0.0);
  // Friction power: eta |f . v_s|.
  EXPECT_DOUBLE_EQ(friction_power(0.9, {-3, 0}, {2, 0}), 0.9 * 6.0);
}

TEST(ThermalContact, ToolTemperatureAndHeatRateUseTheLinearWeights) {
  // phi_b = 0.25: T_tool = 0.75 * 400 + 0.25 * 800 = 500; Q = G (T_p - 500).
  EXPECT_DOUBLE_EQ(tool_temperature_at(0.25, 400, 800), 500.0);
  EXPECT_DOUBLE_EQ(contact_heat_rate(3.0, 900, 0.25, 400, 800), 1200.0);
  EXPECT_EQ(tool_temperature_at(0.0, 400, 800), 400.0);
  EXPECT_EQ(tool_temperature_at(1.0, 400, 800), 800.0);
}

TEST(ThermalContact, ExponentialFactorKeepsItsDigitsAndLimits) {
  EXPECT_EQ(exponential_factor(0.0), 1.0);
  // (1 - e^-x)/x = 1 - x/2 + x^2/6 for small x.
  const double x = 1e-9;
  EXPECT_NEAR(exponential_factor(x), 1.0 - x / 2 + x * x / 6, 1e-18);
  EXPECT_NEAR(exponential_factor(1.0), 1.0 - std::exp(-1.0), 1e-16);
  EXPECT_DOUBLE_EQ(exponential_factor(1e6), 1e-6);
}

// hc = 1e8 over time steps from 1e-12 s to 1e3 s: the update never leaves [T_tool, T_p] (or the
// reverse), matches the closed form, and a step's effective conductance never moves more heat
// than the particle can give, m cp (T_p - T_tool).
TEST(ThermalContact, ExactUpdateNeverOvershootsForStiffContact) {
  const double hc = 1e8, dx = 1.44e-6, rho = 4430, cp = 526, mass = rho * dx * dx;
  for (double dt = 1e-12; dt <= 1e3; dt *= 3.7) {
    for (auto [tp, tt] :
         {std::pair{1000.0, 300.0}, std::pair{300.0, 1000.0}, std::pair{20.0, 20.0}}) {
      const double x = contact_stiffness(hc, dx, dt, mass, cp);
      const double t = relaxed_temperature(tp, tt, x);
      EXPECT_GE(t, std::min(tp, tt)) << "dt " << dt;
      EXPECT_LE(t, std::max(tp, tt)) << "dt " << dt;
      EXPECT_NEAR(t, tt + (tp - tt) * std::exp(-x), 1e-12 * std::abs(tp - tt) + 1e-13);
      const double g = effective_conductance(hc, dx, dt, mass, cp);
      EXPECT_LE(g * dt, mass * cp * (1 + 1e-15)) << "dt " << dt;
      // The heat the effective conductance moves equals the temperature change of the update.
      EXPECT_NEAR(g * (tp - tt) * dt, mass * cp * (tp - t),
                  1e-12 * mass * cp * std::abs(tp - tt) + 1e-18);
    }
  }
}

TEST(ContactForces, CuttingAndPassiveForceSigns) {
  // The tool pushes the particles forward (+x) and down (-y): the workpiece resists the cut
  // (Fc > 0) and lifts the tool (Fp > 0).
  ContactForces f;
  f.normal_x = 150;
  f.friction_x = 50;
  f.normal_y = -100;
  f.friction_y = -20;
  const double direction[2] = {1, 0};
  const CuttingForces c = cutting_forces(f, direction);
  EXPECT_DOUBLE_EQ(c.cutting, 200.0);
  EXPECT_DOUBLE_EQ(c.passive, 120.0);
}

}  // namespace
}  // namespace cosim::contact
