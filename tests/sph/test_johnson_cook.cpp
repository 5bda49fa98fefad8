// Johnson-Cook flow stress and radial return against hand-evaluated values and an independent
// bisection of the return equation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cosim/sph/johnson_cook.hpp"

namespace cosim::sph {
namespace {

const JohnsonCook ti64{};  // Table 1 of PHYSICS.md

TEST(JohnsonCook, FlowStressMatchesTheFormula) {
  const double strain = 0.2, rate = 1e4, temperature = 700;
  const double that = (700.0 - 300.0) / (1836.0 - 300.0);
  const double expected = (852e6 + 338e6 * std::pow(0.2, 0.148)) * (1 + 0.02754 * std::log(1e4)) *
                          (1 - std::pow(that, 0.5961));
  EXPECT_NEAR(flow_stress(ti64, strain, rate, temperature), expected, 1e-6);
}

TEST(JohnsonCook, ClampsRateAndTemperatureTerms) {
  // Below the reference rate the rate term is 1 (not a negative log); below Tr the temperature
  // term is 1 (no pow of a negative number: NaN in the published codes), above Tm it is 0.
  EXPECT_DOUBLE_EQ(flow_stress(ti64, 0, 1e-3, 300), 852e6);
  EXPECT_DOUBLE_EQ(flow_stress(ti64, 0, 0, 20), 852e6);
  EXPECT_TRUE(std::isfinite(flow_stress(ti64, 0.1, 0, 100)));
  EXPECT_DOUBLE_EQ(flow_stress(ti64, 0.1, 10, 2500), 0.0);
  EXPECT_DOUBLE_EQ(homologous_temperature(ti64, 1836), 1.0);
}

// The return equation q* - 3 G x = sigma_y(ep + x, x / dt, T), solved here by plain bisection.
double bisect(double q, double g, double ep, double dt, double t) {
  double lo = 0, hi = q / (3 * g);
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (q - 3 * g * mid - flow_stress(ti64, ep + mid, mid / dt, t) > 0)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(JohnsonCook, RadialReturnSolvesTheConsistencyEquation) {
  const double g = 110e9 / (2 * 1.35);
  struct Case {
    double q, ep, dt, t;
  };
  for (const Case c :
       {Case{1.0e9, 0.0, 1e-9, 300}, Case{1.3e9, 0.3, 1e-8, 300}, Case{2.0e9, 1.5, 1e-9, 900},
        Case{8.6e8, 0.0, 1e-6, 250}, Case{1.2e9, 0.0, 1.0, 300}, Case{5e9, 0.01, 1e-9, 1700}}) {
    ASSERT_GT(c.q, flow_stress(ti64, c.ep, 0, c.t));
    const ReturnResult r = radial_return(ti64, c.q, g, c.ep, c.dt, c.t);
    const double reference = bisect(c.q, g, c.ep, c.dt, c.t);
    EXPECT_NEAR(r.plastic_increment, reference, 1e-12 * (c.ep + reference) + 1e-18)
        << "q = " << c.q << " ep = " << c.ep;
    const double sigma =
        flow_stress(ti64, c.ep + r.plastic_increment, r.plastic_increment / c.dt, c.t);
    EXPECT_NEAR(r.flow_stress, sigma, 1e-6 * sigma);
    EXPECT_GE(r.plastic_increment, 0.0);
    EXPECT_LT(r.iterations, 12) << "Newton should converge in a few steps";
    std::printf("q = %.3e ep = %.3f: %d iterations\n", c.q, c.ep, r.iterations);
  }
}

}  // namespace
}  // namespace cosim::sph
