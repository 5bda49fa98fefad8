// The solver's bounded heat (Solver::bounded_heat): heat handed to particles for one step goes in
// as far as the maximum principle's range lets it, a held temperature takes its share whole
// without moving, and the heat taken is the particles' thermal energy change (first law).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

// Two uniform blocks far apart (no pair between them, so conduction moves nothing in the first
// step, and each block is uniform, held rows included): one at 300 K, one at 400 K with its
// lowest rows held at 400 K; the range is 300 .. 400 K.
std::string two_blocks() {
  return "name = \"bounded heat\"\n[sph]\ndx = 1e-5\n[sph.time]\nend = 1\n"
         "[sph.domain]\nmin = [-1e-4, -1e-4]\nmax = [1e-3, 2e-4]\n"
         "[sph.material]\n[sph.heat_conduction]\n"
         "[[sph.body]]\nshape = \"rectangle\"\nmin = [0.0, 0.0]\nmax = [1e-4, 1e-4]\n"
         "temperature = 300.0\n"
         "[[sph.body]]\nshape = \"rectangle\"\nmin = [5e-4, 0.0]\nmax = [6e-4, 1e-4]\n"
         "temperature = 400.0\n"
         "[[sph.boundary]]\ntemperature = 400.0\n[sph.boundary.region]\n"
         "min = [5e-4, 0.0]\nmax = [6e-4, 2e-5]\n";
}

TEST(BoundedHeat, GoesInWithinTheRangeAndIsBookedAsTaken) {
  const Config config = testing::config_from(two_blocks());
  const Backend backend = Backend::cpu();
  Solver<double> solver(config, backend);
  const HostParticles before = solver.to_host();
  const double cp = config.material.specific_heat;
  ASSERT_EQ(solver.temperature_range().lowest, 300.0);
  ASSERT_EQ(solver.temperature_range().highest, 400.0);

  // Per particle, the temperature change its share asks for [K], by where it is.
  std::vector<double> share(before.size()), expected_change(before.size());
  double expected_taken = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    const bool cold = before.x[i] < 2e-4, held = (before.flags[i] & fixed_temperature_flag) != 0;
    const bool left_half = cold ? before.x[i] < 5e-5 : before.x[i] < 5.5e-4;
    // Cold block: +150 K asked on its left half (100 K fits), -10 K on its right (none fits).
    // Hot block: -50 K asked on its left half (fits), +10 K on its right (none fits); held
    // particles take any share whole and keep 400 K.
    const double asked = cold ? (left_half ? 150.0 : -10.0) : (left_half ? -50.0 : 10.0);
    const double capacity = before.mass[i] * cp;
    share[i] = asked * capacity;
    const double t = before.temperature[i];
    const double change = held ? 0.0 : std::clamp(t + asked, 300.0, 400.0) - t;
    expected_change[i] = change;
    expected_taken += held ? share[i] : change * capacity;
  }
  double* heat = solver.bounded_heat();
  std::copy(share.begin(), share.end(), heat);  // the CPU backend: host memory
  solver.step();

  const HostParticles after = solver.to_host();
  ASSERT_EQ(after.size(), before.size());
  // By particle id (its index at t = 0): the temperature before and the change expected.
  std::vector<double> start(before.size()), change_by_id(before.size());
  for (std::size_t i = 0; i < before.size(); ++i) {
    start[before.id[i]] = before.temperature[i];
    change_by_id[before.id[i]] = expected_change[i];
  }
  double thermal_change = 0;  // [J/m] of the particles whose temperature moves
  for (std::size_t i = 0; i < after.size(); ++i) {
    const std::uint32_t id = after.id[i];
    const double change = after.temperature[i] - start[id];
    EXPECT_GE(after.temperature[i], 300.0) << "particle " << id;
    EXPECT_LE(after.temperature[i], 400.0) << "particle " << id;
    EXPECT_NEAR(change, change_by_id[id], 1e-9) << "particle " << id;
    thermal_change += change * after.mass[i] * cp;
  }
  const double taken = solver.take_bounded_heat();
  EXPECT_NEAR(taken, expected_taken, 1e-12 * std::abs(expected_taken));
  double held_shares = 0;  // [J/m] taken whole by the held particles
  for (std::size_t i = 0; i < before.size(); ++i)
    if (before.flags[i] & fixed_temperature_flag) held_shares += share[i];
  EXPECT_NEAR(taken - held_shares, thermal_change, 1e-12 * std::abs(thermal_change));
  // Taken again: nothing (the array was zeroed), and the next step adds nothing.
  EXPECT_EQ(solver.take_bounded_heat(), 0.0);
}

}  // namespace
}  // namespace cosim::sph
