// The coupled run's first-law guard (HeatBudget) against hand-made books: the heat made (chi W_p +
// Q_fri, removed particles' plastic work included) may not exceed the energy put in (the tool's
// work, the body force's, the kinetic and elastic energy at t = 0) by more than 5% of it; a NaN
// fails, and bodies at rest (no work, no heat) pass; a moving prescribed velocity is not booked.
#include <gtest/gtest.h>

#include <cmath>

#include "cut_record.hpp"

namespace cosim::sph::coupled {
namespace {

Books books(double tool_work, double plastic_work, double friction_heat,
            double removed_plastic_work = 0) {
  Books b;
  b.tool_work = tool_work;
  b.workpiece.plastic_work = plastic_work;
  b.removed.plastic_work = removed_plastic_work;
  b.friction_heat = friction_heat;
  return b;
}

TEST(HeatBudget, TheHeatMadeIsChiTimesThePlasticWorkPlusTheFrictionHeat) {
  const HeatBudget budget = heat_budget(books(2.0, 1.0, 0.3, 0.5), 0.9);
  EXPECT_DOUBLE_EQ(budget.heat_made, 0.9 * 1.5 + 0.3);
  EXPECT_DOUBLE_EQ(budget.allowed(), 2.1);
  EXPECT_FALSE(budget.exceeded());
}

TEST(HeatBudget, MoreHeatThanWorkBeyondTheSlackFails) {
  EXPECT_FALSE(heat_budget(books(1.0, 1.0, 0.14), 0.9).exceeded());  // 1.04: within 5%
  EXPECT_TRUE(heat_budget(books(1.0, 1.0, 0.16), 0.9).exceeded());   // 1.06
  EXPECT_TRUE(heat_budget(books(1.0, std::nan(""), 0.0), 0.9).exceeded());
  EXPECT_FALSE(heat_budget(books(0.0, 0.0, 0.0), 0.9).exceeded());  // at rest
  EXPECT_TRUE(heat_budget(books(0.0, 1e-9, 0.0), 0.9).exceeded());  // heat from no work
}

TEST(HeatBudget, TheBodyForceAndTheInitialMotionPutEnergyIn) {
  Books b = books(0.0, 0.0, 1.0);  // heat from no tool work (a block pressed by a body force)
  EXPECT_TRUE(heat_budget(b, 0.9).exceeded());
  b.body_force_work = 0.6;
  b.initial_mechanical = 0.4;
  const HeatBudget budget = heat_budget(b, 0.9);
  EXPECT_DOUBLE_EQ(budget.energy_in, 1.0);
  EXPECT_FALSE(budget.exceeded());
  b.friction_heat = 1.06;  // beyond 5% of the energy put in
  EXPECT_TRUE(heat_budget(b, 0.9).exceeded());
}

TEST(HeatBudget, IsNotAppliedWhereAPrescribedVelocityMoves) {
  Config config;
  EXPECT_TRUE(budget_applies(config));
  Boundary fixed;
  fixed.prescribe_velocity = true;  // velocity_kind = "fixed": no work
  config.boundaries.push_back(fixed);
  EXPECT_TRUE(budget_applies(config));
  Boundary held;  // a held temperature only
  held.velocity = {1.0, 0.0};
  config.boundaries.push_back(held);
  EXPECT_TRUE(budget_applies(config));
  Boundary moving = fixed;
  moving.velocity = {0.0, -2.0};
  config.boundaries.push_back(moving);
  EXPECT_FALSE(budget_applies(config));
  config.boundaries.back() = fixed;
  config.boundaries.back().velocity_gradient = {0.0, 0.0, 0.0, 1e3};
  EXPECT_FALSE(budget_applies(config));
}

}  // namespace
}  // namespace cosim::sph::coupled
