// A cut without a formed chip (valid = false with a reason) and impossible inputs (InputError
// naming the field) of the chip measure.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "cosim/core/errors.hpp"
#include "synthetic_chip.hpp"

namespace cosim::cutting::synthetic {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

TEST(ChipValidity, FlatBlockHasNoChip) {
  for (double dx : {2.5 * um, 10 * um}) {
    CutFrame f;
    f.dx = dx;
    const SyntheticCut cut = make_cut(
        f, [](Point2) { return false; }, 0.2, 5);
    const ChipMeasure m = measure_chip(cut.input());
    EXPECT_FALSE(m.valid);
    EXPECT_NE(m.reason.find("no chip"), std::string::npos) << m.reason;
    EXPECT_EQ(m.chip_particles, 0u);
    EXPECT_TRUE(std::isnan(m.thickness_max) && std::isnan(m.thickness_mean));
    EXPECT_TRUE(std::isnan(m.shear_angle_from_thickness));
  }
}

TEST(ChipValidity, ToolJustEnteredHasNoFormedChip) {
  CutFrame f;
  // A burr 0.3 h high on the rake face: nothing above the cut line y = h / 2.
  const SyntheticCut burr = make_cut(f, straight_chip(f, 60 * um, 125 * um), 0.0);
  const ChipMeasure b = measure_chip(burr.input());
  EXPECT_FALSE(b.valid);
  EXPECT_NE(b.reason.find("no chip"), std::string::npos) << b.reason;
  // A chip 1.5 h above the cut line: shorter than the root and tip exclusions (h each).
  const SyntheticCut short_chip = make_cut(f, straight_chip(f, 150 * um, 295 * um), 0.0);
  const ChipMeasure s = measure_chip(short_chip.input());
  EXPECT_FALSE(s.valid);
  EXPECT_NE(s.reason.find("no formed chip"), std::string::npos) << s.reason;
  // Lengths in engineering notation with their units (h = 100 um here).
  EXPECT_NE(s.reason.find("the root and tip exclusions take 200.0 um"), std::string::npos)
      << s.reason;
  EXPECT_NE(b.reason.find("y = surface_y + 50.00 um (root_margin_fraction x h)"), std::string::npos)
      << b.reason;
  EXPECT_GT(s.chip_particles, 0u);
  EXPECT_TRUE(std::isnan(s.thickness_min));
}

TEST(ChipValidity, AGridCoarserThanHalfASpacingIsRefused) {
  CutFrame f;
  const SyntheticCut cut = make_cut(f, straight_chip(f, 150 * um, 900 * um), 0.0);
  ChipInput in = cut.input();
  in.options.max_grid_cells = 1024;
  const ChipMeasure m = measure_chip(in);
  EXPECT_FALSE(m.valid);
  EXPECT_NE(m.reason.find("max_grid_cells"), std::string::npos) << m.reason;
}

// Expects InputError whose message names the field.
template <class F>
void expect_input_error(F&& call, const std::string& field) {
  try {
    call();
    ADD_FAILURE() << "no InputError for " << field;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(ChipInputs, ImpossibleInputsAreInputErrorsNamingTheField) {
  CutFrame f;
  SyntheticCut cut = make_cut(f, straight_chip(f, 150 * um, 600 * um), 0.0);
  auto with = [&](auto change) {
    return [&cut, change] {
      ChipInput in = cut.input();
      change(in);
      (void)measure_chip(in);
    };
  };
  expect_input_error(with([](ChipInput& in) { in.dx = 0; }), "dx");
  expect_input_error(with([](ChipInput& in) { in.dx = -2.5e-6; }),
                     "dx must be a positive particle spacing, got -2.500 um");
  expect_input_error(with([](ChipInput& in) { in.dx = nan; }), "dx");
  expect_input_error(with([](ChipInput& in) { in.uncut_chip_thickness = 0; }),
                     "uncut_chip_thickness");
  expect_input_error(with([](ChipInput& in) { in.surface_y = nan; }), "surface_y");
  expect_input_error(with([](ChipInput& in) { in.rake_point.y = nan; }), "rake_point");
  expect_input_error(with([](ChipInput& in) { in.rake_angle = 2.0; }),
                     "rake_angle must be in (-pi/2, pi/2), got 2.000 rad");
  expect_input_error(with([](ChipInput& in) { in.y = in.y.first(in.y.size() - 1); }), "x and y");
  expect_input_error(with([](ChipInput& in) { in.x = {}, in.y = {}; }), "no particles");
  expect_input_error(with([](ChipInput& in) { in.options.grid_cell_factor = 0; }),
                     "grid_cell_factor");
  cut.x[3] = nan;
  expect_input_error(with([](ChipInput&) {}), "x[3]");
  cut.x[3] = 0;
  cut.y[7] = INFINITY;
  expect_input_error(with([](ChipInput&) {}), "y[7]");
  cut.y[7] = 0;
  cut.plastic_strain_rate.assign(cut.x.size() - 2, 1.0);
  expect_input_error(with([](ChipInput&) {}), "plastic_strain_rate");
  cut.plastic_strain_rate.assign(cut.x.size(), 1.0);
  cut.plastic_strain_rate[5] = -1;
  expect_input_error(with([](ChipInput&) {}), "plastic_strain_rate[5]");
  cut.plastic_strain_rate[5] = nan;
  expect_input_error(with([](ChipInput&) {}), "plastic_strain_rate[5]");
  expect_input_error([] { (void)merchant_shear_angle(0.0, 0.0); }, "compression ratio");
  expect_input_error([] { (void)merchant_shear_angle(0.5, 2.0); }, "rake_angle");
}

}  // namespace
}  // namespace cosim::cutting::synthetic
