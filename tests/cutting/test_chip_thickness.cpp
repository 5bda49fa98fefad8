// Chip thickness of synthetic chips of known shape (straight, serrated, curled; lattice and
// jittered) against the thickness they were built with.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "synthetic_chip.hpp"

namespace cosim::cutting::synthetic {
namespace {

constexpr double deg = M_PI / 180.0;

// The cases every shape is run on: two spacings, two rake angles, lattice and 0.2 dx jitter.
struct Case {
  double dx;      // [m]
  double gamma;   // [rad]
  double jitter;  // [-] of dx, per coordinate, uniform
};
std::vector<Case> cases() {
  std::vector<Case> all;
  for (double dx : {2.5 * um, 10 * um}) {
    for (double gamma : {0.0, 10 * deg}) {
      for (double jitter : {0.0, 0.2}) all.push_back({dx, gamma, jitter});
    }
  }
  return all;
}

CutFrame frame_of(const Case& c) {
  CutFrame f;
  f.dx = c.dx, f.gamma = c.gamma;
  return f;
}

std::string describe(const Case& c) {
  char text[96];
  std::snprintf(text, sizeof text, "dx %.1f um, gamma %.0f deg, jitter %.1f dx", c.dx / um,
                c.gamma / deg, c.jitter);
  return text;
}

void report(const char* shape, const Case& c, const ChipMeasure& m, double want_max,
            double want_min, double want_mean) {
  std::printf("[ measure  ] %-9s %-34s max %+.2f dx, min %+.2f dx, mean %+.2f dx (%zu points)\n",
              shape, describe(c).c_str(), (m.thickness_max - want_max) / c.dx,
              (m.thickness_min - want_min) / c.dx, (m.thickness_mean - want_mean) / c.dx,
              m.surface_points);
}

// The workpiece never counts, the chip above the cut line does, and the profile is usable.
void expect_sound(const SyntheticCut& cut, const ChipMeasure& m) {
  ASSERT_TRUE(m.valid) << m.reason;
  EXPECT_EQ(m.chip_particles, cut.chip_above_cut_line());
  EXPECT_GT(m.surface_points, 20u);
  EXPECT_EQ(m.surface_points, std::size_t(std::count_if(m.profile.begin(), m.profile.end(),
                                                        [](auto& s) { return s.formed; })));
  EXPECT_GT(m.formed_length, 0.3 * m.chip_length);
}

// Tolerance 1 dx for a constant thickness: each of the two surfaces of a lattice chip is known to
// about half a spacing (the region a row of particles stands for), so their distance to 1 dx.
TEST(ChipThickness, StraightChipAlongTheRakeFaceHasItsThickness) {
  const double t = 150 * um, length = 900 * um;
  for (const Case& c : cases()) {
    SCOPED_TRACE(describe(c));
    const CutFrame f = frame_of(c);
    const SyntheticCut cut = make_cut(f, straight_chip(f, t, length), c.jitter, 11);
    const ChipMeasure m = measure_chip(cut.input());
    expect_sound(cut, m);
    report("straight", c, m, t, t, t);
    EXPECT_NEAR(m.thickness_max, t, c.dx);
    EXPECT_NEAR(m.thickness_min, t, c.dx);
    EXPECT_NEAR(m.thickness_mean, t, c.dx);
    // The inner surface runs from the cut line (y = h / 2) along the rake face to the chip's end,
    // and may go on across part of the square end to the tip.
    const double cut_to_end = length - (f.h / 2 - f.rake_point.y) / std::cos(f.gamma);
    EXPECT_GE(m.chip_length, cut_to_end - 3 * c.dx);
    EXPECT_LE(m.chip_length, cut_to_end + t + 3 * c.dx);
  }
}

// Tolerance 1.5 dx at the teeth and valleys: on top of the two half spacings, a sharp tooth
// (69 deg apex) sampled on a lattice loses up to about half a spacing at its apex.
TEST(ChipThickness, SerratedChipHasItsTeethAndValleys) {
  const double t_min = 87 * um, t_max = 160 * um, period = 100 * um, length = 900 * um;
  for (const Case& c : cases()) {
    SCOPED_TRACE(describe(c));
    const CutFrame f = frame_of(c);
    const SyntheticCut cut =
        make_cut(f, serrated_chip(f, t_min, t_max, period, length), c.jitter, 12);
    const ChipMeasure m = measure_chip(cut.input());
    expect_sound(cut, m);
    // The built thickness averaged over the same positions along the chip as the measure.
    double integral = 0, span = 0, last_s = 0, last_t = 0;
    bool first = true;
    for (const ThicknessSample& s : m.profile) {
      if (!s.formed) continue;
      const double u = f.along(s.inner_point), phase = u / period - std::floor(u / period);
      const double built = t_min + (t_max - t_min) * (1.0 - std::abs(2.0 * phase - 1.0));
      if (!first) integral += 0.5 * (built + last_t) * (s.position - last_s);
      if (!first) span += s.position - last_s;
      first = false, last_s = s.position, last_t = built;
    }
    const double want_mean = integral / span;
    report("serrated", c, m, t_max, t_min, want_mean);
    EXPECT_NEAR(m.thickness_max, t_max, 1.5 * c.dx);
    EXPECT_NEAR(m.thickness_min, t_min, 1.5 * c.dx);
    EXPECT_NEAR(m.thickness_mean, want_mean, c.dx);
  }
}

// The chip leaves the rake face and curls (rake side radius R + t, free side R): the thickness
// is still t, measured along the whole curl (tolerance 1 dx as for the straight chip).
TEST(ChipThickness, CurledChipLeavingTheRakeFaceHasItsThickness) {
  const double t = 150 * um, radius = 150 * um, u_leave = 300 * um, sweep = 120 * deg;
  for (const Case& c : cases()) {
    SCOPED_TRACE(describe(c));
    const CutFrame f = frame_of(c);
    const SyntheticCut cut = make_cut(f, curled_chip(f, t, radius, u_leave, sweep), c.jitter, 13);
    const ChipMeasure m = measure_chip(cut.input());
    expect_sound(cut, m);
    report("curled", c, m, t, t, t);
    EXPECT_NEAR(m.thickness_max, t, c.dx);
    EXPECT_NEAR(m.thickness_min, t, c.dx);
    EXPECT_NEAR(m.thickness_mean, t, c.dx);
    // Most of the formed chip is on the curl, where the chip has left the rake face.
    std::size_t on_curl = 0;
    for (const ThicknessSample& s : m.profile) {
      on_curl += s.formed && f.along(s.inner_point) > u_leave + 0.25 * radius &&
                 f.ahead(s.inner_point) > 10 * um;
    }
    EXPECT_GT(on_curl, m.surface_points / 2);
    // The rake side, R + t from the centre over the sweep, from the cut line, and perhaps a part
    // of the square end.
    const double straight = u_leave - (f.h / 2 - f.rake_point.y) / std::cos(f.gamma);
    EXPECT_GE(m.chip_length, straight + (radius + t) * sweep - 3 * c.dx);
    EXPECT_LE(m.chip_length, straight + (radius + t) * sweep + t + 3 * c.dx);
  }
}

// One stray particle a spacing off the free surface, and a detached clump far from the chip,
// do not set the result.
TEST(ChipThickness, StrayParticlesDoNotSetTheThickness) {
  const double t = 150 * um, length = 900 * um;
  for (double dx : {2.5 * um, 10 * um}) {
    CutFrame f;
    f.dx = dx;
    SyntheticCut cut = make_cut(f, straight_chip(f, t, length), 0.0);
    const std::size_t chip = cut.chip_above_cut_line();
    const Point2 stray = f.on_rake(450 * um, t + 1.0 * dx);
    cut.x.push_back(stray.x), cut.y.push_back(stray.y), cut.is_chip.push_back(0);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        cut.x.push_back(700 * um + i * dx), cut.y.push_back(800 * um + j * dx);
        cut.is_chip.push_back(0);
      }
    }
    const ChipMeasure m = measure_chip(cut.input());
    ASSERT_TRUE(m.valid) << m.reason;
    std::printf("[ measure  ] stray     dx %.1f um: max %+.2f dx, min %+.2f dx\n", dx / um,
                (m.thickness_max - t) / dx, (m.thickness_min - t) / dx);
    EXPECT_NEAR(m.thickness_max, t, dx);
    EXPECT_NEAR(m.thickness_min, t, dx);
    EXPECT_LE(m.chip_particles, chip + 1);  // the clump is not part of the chip
    EXPECT_GE(m.chip_particles, chip);
  }
}

}  // namespace
}  // namespace cosim::cutting::synthetic
