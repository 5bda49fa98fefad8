// Shear angle of a cut: Merchant's relation from the measured chip thickness, and the primary
// shear zone fitted in a synthetic plastic strain rate field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "synthetic_chip.hpp"

namespace cosim::cutting::synthetic {
namespace {

constexpr double deg = M_PI / 180.0;

TEST(ShearAngle, MerchantRelationAtKnownRatios) {
  // r = 1, gamma = 0: the shear plane halves the right angle.
  EXPECT_NEAR(merchant_shear_angle(1.0, 0.0), 45 * deg, 1e-15);
  // gamma = 0: tan(phi) = r.
  EXPECT_NEAR(merchant_shear_angle(0.625, 0.0), std::atan(0.625), 1e-15);
  // gamma = 10 deg, r = 0.5: tan(phi) = 0.5 cos(10) / (1 - 0.5 sin(10)) = 0.539221...
  EXPECT_NEAR(std::tan(merchant_shear_angle(0.5, 10 * deg)), 0.53922127, 1e-8);
  // r sin(gamma) > 1 (a thinner chip than the cut on a steep rake face): phi past 90 deg.
  EXPECT_GT(merchant_shear_angle(2.0, 40 * deg), 90 * deg);
}

// A straight chip of known thickness t: phi from the measure is Merchant's phi of r = h / t to
// within what the 1 dx thickness tolerance allows (d phi = |d phi / d t| dx).
TEST(ShearAngle, FromTheThicknessOfAStraightChip) {
  const double t = 160 * um, length = 900 * um;
  for (double gamma : {0.0, 10 * deg}) {
    for (double dx : {2.5 * um, 10 * um}) {
      CutFrame f;
      f.dx = dx, f.gamma = gamma;
      const SyntheticCut cut = make_cut(f, straight_chip(f, t, length), 0.2, 21);
      const ChipMeasure m = measure_chip(cut.input());
      ASSERT_TRUE(m.valid) << m.reason;
      auto merchant = [gamma](double r) {
        return std::atan(r * std::cos(gamma) / (1 - r * std::sin(gamma)));
      };
      EXPECT_NEAR(m.compression_ratio, f.h / m.thickness_mean, 1e-15);
      EXPECT_NEAR(m.shear_angle_from_thickness, merchant(f.h / m.thickness_mean), 1e-12);
      const double slope = std::abs(merchant(f.h / (t + dx)) - merchant(f.h / t)) / dx;
      std::printf("[ measure  ] merchant  gamma %2.0f deg dx %4.1f um: phi %.3f deg, built %.3f\n",
                  gamma / deg, dx / um, m.shear_angle_from_thickness / deg,
                  merchant(f.h / t) / deg);
      EXPECT_NEAR(m.shear_angle_from_thickness, merchant(f.h / t), 1.05 * slope * dx);
      if (gamma == 0.0) {
        EXPECT_NEAR(m.shear_angle_from_thickness, std::atan(f.h / t), slope * dx);
      }
    }
  }
}

// A band of high plastic strain rate along a line from the tool's edge (x_edge, -h) up to the
// surface at angle phi, Gaussian across (half-width w); noise of up to 15 % of the peak
// everywhere and spikes of twice the peak on one particle in 500; with secondary_zone, 1.5 times
// the peak in the layer of 2 dx along the rake face (in the band and in the chip).
void shear_band(SyntheticCut& cut, double phi, std::uint64_t seed, bool secondary_zone) {
  const CutFrame& f = cut.frame;
  const double peak = 2e6, w = std::max(6 * um, 1.5 * f.dx);  // [1/s], [m]
  const Point2 edge{f.rake_point.x + 2 * um, f.surface_y - f.h};
  std::mt19937_64 random(seed);
  auto uniform = [&] { return double(random() >> 11) * 0x1.0p-53; };
  cut.plastic_strain_rate.assign(cut.x.size(), 0.0);
  for (std::size_t p = 0; p < cut.x.size(); ++p) {
    const double ex = cut.x[p] - edge.x, ey = cut.y[p] - edge.y;
    const double across = -ex * std::sin(phi) + ey * std::cos(phi);  // distance from the line
    const double along = ex * std::cos(phi) + ey * std::sin(phi);
    double rate = 0.15 * peak * uniform();
    if (along > -w && cut.y[p] <= f.surface_y + w) {
      rate += peak * std::exp(-(across * across) / (w * w));
    }
    const bool rake_layer = f.ahead({cut.x[p], cut.y[p]}) < 2 * f.dx && cut.y[p] > edge.y;
    if (secondary_zone && rake_layer) rate = std::max(rate, 1.5 * peak);
    if (uniform() < 2e-3) rate = 2 * peak;
    cut.plastic_strain_rate[p] = rate;
  }
}

void expect_band_found(double dx, double phi, bool secondary_zone) {
  CutFrame f;
  f.dx = dx;
  SyntheticCut cut = make_cut(f, straight_chip(f, 160 * um, 600 * um), 0.2, 31);
  shear_band(cut, phi, 32, secondary_zone);
  ChipInput in = cut.input();
  if (secondary_zone) in.options.strain_rate_rake_clearance = 3 * dx;
  const ChipMeasure m = measure_chip(in);
  ASSERT_TRUE(m.strain_rate_valid) << m.strain_rate_reason;
  std::printf("[ measure  ] band%s phi %2.0f deg dx %4.1f um: found %.2f deg (%zu points)\n",
              secondary_zone ? "+rake" : "     ", phi / deg, dx / um,
              m.shear_angle_from_strain_rate / deg, m.shear_zone_points);
  EXPECT_NEAR(m.shear_angle_from_strain_rate, phi, 3 * deg);
  EXPECT_GE(m.shear_zone_points, 3u);
  // The line starts at the edge and meets the surface h / tan(phi) ahead of it.
  EXPECT_NEAR(m.shear_zone_at_cut_depth.x, f.rake_point.x + 2 * um, 4 * dx);
  EXPECT_NEAR(m.shear_zone_at_surface.x, f.rake_point.x + 2 * um + f.h / std::tan(phi),
              4 * dx + 0.1 * f.h / std::tan(phi));
}

TEST(ShearAngle, FromTheStrainRateBand) {
  for (double dx : {2.5 * um, 10 * um}) {
    for (double phi : {25 * deg, 35 * deg, 45 * deg}) {
      SCOPED_TRACE(::testing::Message() << "dx " << dx / um << " um, phi " << phi / deg);
      expect_band_found(dx, phi, false);
    }
  }
}

// A secondary shear zone hotter than the band along the rake face, kept out by the caller's
// clearance (3 dx); the slices whose band reaches into the clearance give no point. (At
// dx = h / 10 the clearance takes a third of the band and too few slices are left.)
TEST(ShearAngle, FromTheStrainRateBandBesideAHotRakeFace) {
  for (double dx : {2.5 * um, 5 * um}) {
    for (double phi : {25 * deg, 35 * deg, 45 * deg}) {
      SCOPED_TRACE(::testing::Message() << "dx " << dx / um << " um, phi " << phi / deg);
      expect_band_found(dx, phi, true);
    }
  }
}

TEST(ShearAngle, NoStrainRateGivesNaNAndAReason) {
  CutFrame f;
  SyntheticCut cut = make_cut(f, straight_chip(f, 160 * um, 600 * um), 0.0);
  const ChipMeasure none = measure_chip(cut.input());
  EXPECT_TRUE(none.valid) << none.reason;
  EXPECT_FALSE(none.strain_rate_valid);
  EXPECT_TRUE(std::isnan(none.shear_angle_from_strain_rate));
  EXPECT_NE(none.strain_rate_reason.find("no plastic_strain_rate"), std::string::npos);
  cut.plastic_strain_rate.assign(cut.x.size(), 0.0);
  const ChipMeasure zero = measure_chip(cut.input());
  EXPECT_FALSE(zero.strain_rate_valid);
  EXPECT_TRUE(std::isnan(zero.shear_angle_from_strain_rate));
  EXPECT_NE(zero.strain_rate_reason.find("zero"), std::string::npos) << zero.strain_rate_reason;
  EXPECT_EQ(zero.shear_zone_points, 0u);
}

}  // namespace
}  // namespace cosim::cutting::synthetic
