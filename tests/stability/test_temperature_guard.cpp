// The workpiece's maximum-principle guard (TemperatureRange): a heat-conduction step far above
// the thermal bound is stopped as a numerical failure naming the step, the particle, its
// temperature and the bounds, with the state left at the last good step and the standalone run's
// failure outputs written; at the stable step the same block and the shipped heat block run
// through it untripped, every temperature inside the range.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/sph/run.hpp"
#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

namespace fs = std::filesystem;

// A 1 mm Ti6Al4V block at 400 K, 20 x 20 particles, its three outer layers held at 300 K.
Config heat_block(double thermal_safety) {
  Config c = testing::config_from(
      "name = \"guarded heat block\"\n[sph]\ndx = 5e-5\n[sph.time]\nend = 5e-3\n"
      "[sph.domain]\nmin = [-1e-3, -1e-3]\nmax = [2e-3, 2e-3]\n"
      "[sph.material]\ndensity = 4430.0\nspecific_heat = 526.0\nconductivity = 6.8\n"
      "[sph.heat_conduction]\n"
      "[[sph.body]]\nshape = \"rectangle\"\nmin = [-1.5e-4, -1.5e-4]\nmax = [1.1e-3, 1.1e-3]\n"
      "temperature = 400.0\n"
      "[[sph.boundary]]\ntemperature = 300.0\n[sph.boundary.region]\nmin = [0.0, 0.0]\n"
      "max = [9.6e-4, 9.6e-4]\noutside = true\n");
  // Beyond what the door takes ((0, 1]): a step far above the thermal bound, on purpose.
  c.numerics.thermal_safety = thermal_safety;
  return c;
}

std::pair<double, double> temperature_extremes(const HostParticles& p) {
  const auto [lo, hi] = std::minmax_element(p.temperature.begin(), p.temperature.end());
  return {*lo, *hi};
}

TEST(TemperatureRange, TheSlackIsAShareOfTheSpreadAndAtLeastTheMinimum) {
  TemperatureRange r{300.0, 400.0, false, true};
  EXPECT_DOUBLE_EQ(r.slack(), 5.0);  // 5% of 100 K
  TemperatureRange flat{300.0, 300.0, false, true};
  EXPECT_DOUBLE_EQ(flat.slack(), 3e-3);  // the rounding share of 300 K, above the 1 mK minimum
  r.widen(250.0, std::nan(""));          // a NaN widens nothing
  EXPECT_DOUBLE_EQ(r.lowest, 250.0);
  EXPECT_DOUBLE_EQ(r.highest, 400.0);
}

TEST(TemperatureGuard, TheRangeIsThatOfTheInitialAndHeldTemperatures) {
  Solver<double> solver(heat_block(1.0), Backend::cpu());
  const TemperatureRange& r = solver.temperature_range();
  EXPECT_TRUE(r.guarded);
  EXPECT_FALSE(r.heated);
  EXPECT_DOUBLE_EQ(r.lowest, 300.0);
  EXPECT_DOUBLE_EQ(r.highest, 400.0);
  // A hook's heat is not the solver's to know: the guard is off until its owner sets the range.
  solver.set_external_load_hook(
      [](const ParticleView<double>&, const ExternalLoads<double>&, double, double) {});
  EXPECT_FALSE(solver.temperature_range().guarded);
}

TEST(TemperatureGuard, AtTheStableStepTheBlockRunsThroughUntripped) {
  Solver<double> solver(heat_block(1.0), Backend::cpu());
  ASSERT_NO_THROW(solver.advance_to(200 * solver.dt()));
  const auto [lo, hi] = temperature_extremes(solver.to_host());
  // The explicit Brookshaw step below its bound keeps every temperature inside the range.
  EXPECT_GE(lo, 300.0 - 1e-9);
  EXPECT_LE(hi, 400.0 + 1e-9);
  EXPECT_LT(lo, 399.0);  // heat did flow: the test would pass vacuously on a frozen block
}

TEST(TemperatureGuard, AHeatStepFarAboveTheThermalBoundIsStopped) {
  Solver<double> solver(heat_block(8.0), Backend::cpu());
  std::string message;
  try {
    solver.advance_to(solver.config().end_time);
  } catch (const NumericalError& error) {
    message = error.what();
  }
  // Named as the maximum principle's failure (without the guard the ringing grows until a
  // temperature is not finite, a later and different failure, or not at all in the run).
  EXPECT_NE(message.find("maximum principle"), std::string::npos) << message;
  EXPECT_NE(message.find("particle id"), std::string::npos) << message;
  // The first step already undershoots next to a held corner (at 4x the bound: 280.6 K there;
  // the test block runs 5 ms at up to 3x without leaving the range).
  EXPECT_NE(message.find("sph: step 1 "), std::string::npos) << message;
  EXPECT_NE(message.find("300.0 K .. 400.0 K"), std::string::npos) << message;
  EXPECT_NE(message.find("last good step 0"), std::string::npos) << message;
  // The state is the last good step's: the initial one.
  const auto [lo, hi] = temperature_extremes(solver.to_host());
  EXPECT_DOUBLE_EQ(lo, 300.0);
  EXPECT_DOUBLE_EQ(hi, 400.0);
  EXPECT_EQ(solver.step_count(), 0);
}

TEST(TemperatureGuard, TheStandaloneRunWritesTheLastGoodStateOnFailure) {
  const fs::path out = fs::temp_directory_path() / ("cosim_guard_" + std::to_string(::getpid()));
  Config config = heat_block(8.0);
  config.end_time = 0.05;  // rows every 10 ms: the run takes the solver's (unstable) step
  config.output.interval = 0.01;
  EXPECT_THROW(run_standalone(config, Backend::cpu(), out.string(), 0), NumericalError);
  EXPECT_TRUE(fs::exists(out / "particles_last_good.vtu"));
  std::ifstream file(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(file);
  EXPECT_EQ(summary.value("status", ""), "numerical_failure");
  EXPECT_NE(summary.value("reason", "").find("maximum principle"), std::string::npos);
  fs::remove_all(out);
}

TEST(TemperatureGuard, TheShippedHeatBlockRunsThroughUntripped) {
  Scene scene = load_scene(std::string(COSIM_SOURCE_DIR) + "/launch/scenes/sph_heat_block.toml",
                           {"sph.time.end=2e-4"});
  const Config config = read_config(scene.root());
  Solver<double> solver(config, Backend::cpu());
  ASSERT_NO_THROW(solver.advance_to(config.end_time));
  const auto [lo, hi] = temperature_extremes(solver.to_host());
  EXPECT_GE(lo, 300.0 - 1e-9);
  EXPECT_LE(hi, 400.0 + 1e-9);
}

}  // namespace
}  // namespace cosim::sph
