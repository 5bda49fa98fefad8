// The tool partner's maximum-principle guard against hand-made windows: the bounds taken from
// the initial, Dirichlet and particle temperatures, the slack, and friction heat lifting the upper
// bound only.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/fem/temperature_bounds.hpp"

namespace cosim::fem {
namespace {

// One segment in contact with particles at `particle_temperature` (hc l_p = 2 W/(m K), split
// between the ends with phi = 0.25 / 0.75), friction heat `friction` [W/m] on end a.
coupling::WorkpieceToTool one_segment(double particle_temperature, double friction = 0) {
  coupling::WorkpieceToTool w;
  const double g = 2.0, pa = 0.25, pb = 0.75;
  w.contact_matrix_aa = {g * pa * pa};
  w.contact_matrix_ab = {g * pa * pb};
  w.contact_matrix_bb = {g * pb * pb};
  w.weighted_temperature_a = {g * pa * particle_temperature};
  w.weighted_temperature_b = {g * pb * particle_temperature};
  w.friction_heat_a = {friction};
  w.friction_heat_b = {0};
  return w;
}

TEST(TemperatureBounds, TheRangeOfTheDrivingTemperatures) {
  TemperatureBounds bounds(20.0, 300.0);  // tool at 20 K, a Dirichlet face at 300 K
  bounds.add_window(one_segment(1000.0));
  EXPECT_DOUBLE_EQ(bounds.lowest(), 20.0);
  EXPECT_DOUBLE_EQ(bounds.highest(), 1000.0);  // F_a / (H_aa + H_ab) is the particles' 1000 K
  EXPECT_FALSE(bounds.heated());
  EXPECT_NO_THROW(bounds.check(0, {20.0, 500.0, 1000.0}));
  // Slack: 5% of the spread. 1040 K is within it (spread 1020 K, slack 51 K), 1200 K not.
  EXPECT_NO_THROW(bounds.check(0, {20.0, 1040.0}));
  try {
    bounds.check(3, {20.0, 500.0, 1200.0});
    FAIL() << "no NumericalError";
  } catch (const NumericalError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("node 2 after window 3"), std::string::npos) << message;
    EXPECT_NE(message.find("maximum principle"), std::string::npos) << message;
  }
  EXPECT_THROW(bounds.check(4, {-100.0}), NumericalError);  // below the coolest source
}

TEST(TemperatureBounds, FrictionHeatLiftsOnlyTheUpperBound) {
  TemperatureBounds bounds(300.0, std::nullopt);
  bounds.add_window(one_segment(300.0, 5.0));
  EXPECT_TRUE(bounds.heated());
  EXPECT_NO_THROW(bounds.check(0, {300.0, 5000.0}));  // a source may heat beyond the range
  // It cannot cool: 200 K below 300 K is within the slack of this spread (5% of 4,900 K), 1300 K
  // below is not (5% of 6,000 K).
  EXPECT_NO_THROW(bounds.check(0, {100.0, 5000.0}));
  EXPECT_THROW(bounds.check(0, {-1000.0, 5000.0}), NumericalError);
}

}  // namespace
}  // namespace cosim::fem
