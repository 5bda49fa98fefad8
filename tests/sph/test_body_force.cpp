// A free block under a body force: every particle falls with v = g t and y = y0 + g t^2 / 2
// (leapfrog is exact for constant acceleration), with no stress.
#include <gtest/gtest.h>

#include <cmath>

#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

TEST(BodyForce, FreeBlockFallsWithTheBodyForce) {
  const Config config = testing::config_from(
      "name = \"falling block\"\n[sph]\ndx = 1e-3\n[sph.time]\nend = 1\n"
      "[sph.domain]\nmin = [-1, -1]\nmax = [1, 1]\n"
      "[sph.material]\ndensity = 1000\nyoungs_modulus = 1e6\npoisson_ratio = 0.3\n"
      "[sph.mechanics]\nbody_force = [2, -9.81]\n[sph.artificial_viscosity]\n[sph.xsph]\n"
      "[[sph.body]]\nshape = \"rectangle\"\nmin = [0, 0]\nmax = [0.01, 0.01]\n");
  Solver<double> solver(config, Backend::cpu());
  const HostParticles start = solver.to_host();
  const double end = 0.02;
  solver.advance_to(end);
  const HostParticles p = solver.to_host();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t k = p.id[i];
    ASSERT_NEAR(p.vx[i], 2 * end, 1e-9);
    ASSERT_NEAR(p.vy[i], -9.81 * end, 1e-9);
    ASSERT_NEAR(p.x[i] - start.x[k], 0.5 * 2 * end * end, 1e-9);
    ASSERT_NEAR(p.y[i] - start.y[k], -0.5 * 9.81 * end * end, 1e-9);
    ASSERT_NEAR(p.pressure[i], 0.0, 1e-6);
  }
}

}  // namespace
}  // namespace cosim::sph
