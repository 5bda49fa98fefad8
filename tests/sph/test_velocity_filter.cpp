// The XSPH velocity filter ([sph.xsph] velocity_filter): it leaves a linear velocity field alone
// inside the body (a homogeneous deformation evolves as without it) and damps the lattice's
// zero-energy mode (alternate particles moving against each other), which the SPH velocity
// gradient does not see and which nothing else in an elastic block damps.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

constexpr double dx = 1e-5;  // [m]
constexpr int side = 40;     // particles along each side

std::string block(double filter, const std::string& velocity) {
  using testing::number;
  return "name = \"filter\"\n[sph]\ndx = " + number(dx) +
         "\n[sph.time]\nend = 1.0\n[sph.domain]\nmin = [-1e-3, -1e-3]\nmax = [1e-3, 1e-3]\n"
         "[sph.material]\n[sph.mechanics]\n[sph.xsph]\nvelocity_filter = " +
         number(filter) + "\n[[sph.body]]\nshape = \"rectangle\"\nmin = [0, 0]\nmax = [" +
         number((side - 1) * dx) + ", " + number((side - 1) * dx) + "]\n" + velocity;
}

// A particle the surface's disturbance of one step cannot reach: a step's loops pass it on by at
// most 2 h = 3 dx each (the velocity gradient, the forces), and the filter's sum by 3 dx more.
bool interior(double x, double y) {
  const double margin = 9 * dx, far = (side - 1) * dx - margin;
  return x > margin && x < far && y > margin && y < far;
}

TEST(VelocityFilter, LeavesALinearVelocityFieldAloneInsideTheBody) {
  // A slow homogeneous stretch and spin (v = G x): a step with the filter and without.
  const std::string field = "velocity_gradient = [30.0, -20.0, 20.0, -10.0]\n";
  Solver<double> plain(testing::config_from(block(0.0, field)), Backend::cpu());
  Solver<double> filtered(testing::config_from(block(0.2, field)), Backend::cpu());
  plain.step();
  filtered.step();
  const HostParticles a = plain.to_host(), b = filtered.to_host();
  double worst = 0, scale = 0;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!interior(a.x[i], a.y[i])) continue;
    worst = std::max({worst, std::abs(a.vx[i] - b.vx[i]), std::abs(a.vy[i] - b.vy[i])});
    scale = std::max({scale, std::abs(a.vx[i]), std::abs(a.vy[i])});
    ++compared;
  }
  ASSERT_GT(compared, 400u);
  EXPECT_LT(worst, 1e-9 * scale) << "worst " << worst << " m/s of " << scale;
}

// The zero-energy mode's kinetic energy after `steps` steps [J/m], starting from alternate
// particles (a checkerboard) moving at +-1 mm/s along x.
double mode_energy(double filter, int steps) {
  Config config = testing::config_from(block(filter, ""));
  Solver<double> solver(config, Backend::cpu());
  bool given = false;
  solver.set_external_load_hook(
      [&](const ParticleView<double>& view, const ExternalLoads<double>& loads, double, double dt) {
        if (given) return;
        given = true;
        // One impulse: force = m dv / dt on each particle (host backend: plain pointers).
        for (std::size_t i = 0; i < view.count; ++i) {
          const long column = std::lround(view.x[i] / dx), row = std::lround(view.y[i] / dx);
          const double sign = (column + row) % 2 == 0 ? 1.0 : -1.0;
          loads.force_x[i] = view.mass[i] * sign * 1e-3 / dt;
        }
      });
  for (int k = 0; k < steps; ++k) solver.step();
  return solver.energies().kinetic;
}

TEST(VelocityFilter, DampsTheLatticesZeroEnergyMode) {
  const double start = mode_energy(0.0, 1);
  const double plain = mode_energy(0.0, 400), filtered = mode_energy(0.01, 400);
  // Without the filter the mode keeps most of its energy (no stress resists it, artificial
  // viscosity is off); a filter of 0.01 per step takes nearly all of it (the interior's
  // checkerboard loses 1% of its amplitude a step; the surface's particles, with fewer
  // neighbours, less).
  EXPECT_GT(plain, 0.5 * start) << plain << " of " << start;
  EXPECT_LT(filtered, 0.05 * start) << filtered << " of " << start << " (plain " << plain << ")";
}

}  // namespace
}  // namespace cosim::sph
