// The colliding rubber rings of Gray, Monaghan and Swift (2001): with artificial stress the rings
// bounce and stay whole with the total energy bounded; without it the tensile instability
// breaks them (a documented hard case, asserted as such), with the energy still bounded and every
// value finite (docs/stability.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

// Rubber: rho0 = 1200 kg/m3, E = 1e7 Pa, nu = 0.4 (c0 = 118 m/s); rings of radii 3 and 4 cm
// approaching at 0.059 c0 each, dx = 2 mm (CI size: 5 particles across the ring wall).
std::string scene(bool artificial_stress) {
  std::string text =
      "name = \"rubber rings\"\n[sph]\ndx = 0.002\n[sph.time]\nend = 1.0\ncheck_interval = 10\n"
      "[sph.domain]\nmin = [-0.3, -0.3]\nmax = [0.3, 0.3]\n"
      "[sph.material]\ndensity = 1200\nyoungs_modulus = 1e7\npoisson_ratio = 0.4\n"
      "[sph.mechanics]\n[sph.artificial_viscosity]\nalpha = 1\nbeta = 1\n"
      "[sph.xsph]\nepsilon = 0.5\n";
  if (artificial_stress) text += "[sph.artificial_stress]\nepsilon = 0.3\nexponent = 4\n";
  for (int side : {-1, 1})
    text += "[[sph.body]]\nshape = \"ring\"\ncenter = [" + testing::number(side * 0.0405) +
            ", 0]\ninner_radius = 0.03\nouter_radius = 0.04\nvelocity = [" +
            testing::number(-side * 0.059 * 118.0) + ", 0]\n";
  return text;
}

struct RingState {
  double velocity_x = 0;          // [m/s] of the centre of mass
  std::size_t largest_piece = 0;  // particles in the largest connected piece
  std::size_t particles = 0;
};

// Pieces: particles of one ring joined when closer than 1.5 dx (union-find, O(n^2): small n).
RingState ring_state(const HostParticles& p, bool first_ring, std::uint32_t first_count,
                     double dx) {
  std::vector<std::size_t> members;
  for (std::size_t i = 0; i < p.size(); ++i)
    if ((p.id[i] < first_count) == first_ring) members.push_back(i);
  RingState s;
  s.particles = members.size();
  double mass = 0;
  for (std::size_t i : members) {
    s.velocity_x += p.mass[i] * p.vx[i];
    mass += p.mass[i];
  }
  s.velocity_x /= mass;
  std::vector<std::size_t> parent(members.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](std::size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (std::size_t a = 0; a < members.size(); ++a)
    for (std::size_t b = a + 1; b < members.size(); ++b)
      if (std::hypot(p.x[members[a]] - p.x[members[b]], p.y[members[a]] - p.y[members[b]]) <
          1.5 * dx)
        parent[root(a)] = root(b);
  std::vector<std::size_t> size(members.size(), 0);
  for (std::size_t a = 0; a < members.size(); ++a)
    s.largest_piece = std::max(s.largest_piece, ++size[root(a)]);
  return s;
}

struct RunResult {
  RingState left, right;
  double initial_energy = 0, max_energy = 0;
  bool stopped = false, finite = true;  // a NumericalError; every position and velocity finite
};

RunResult run(bool artificial_stress, double end) {
  const Config config = testing::config_from(scene(artificial_stress));
  Solver<double> solver(config, Backend::cpu());
  const std::uint32_t first_count = std::uint32_t(solver.particle_count() / 2);
  RunResult r;
  const Energies e0 = solver.energies();
  r.initial_energy = r.max_energy = e0.kinetic + e0.elastic;
  for (int k = 1; k <= 40; ++k) {
    try {
      solver.advance_to(end * k / 40);
    } catch (const NumericalError& error) {
      std::printf("rings (artificial stress %d): stopped: %s\n", artificial_stress, error.what());
      r.stopped = true;
      break;
    }
    const Energies e = solver.energies();
    r.max_energy = std::max(r.max_energy, e.kinetic + e.elastic);
  }
  const HostParticles p = solver.to_host();
  for (std::size_t i = 0; i < p.size(); ++i)
    r.finite = r.finite && std::isfinite(p.x[i]) && std::isfinite(p.y[i]) &&
               std::isfinite(p.vx[i]) && std::isfinite(p.vy[i]);
  r.left = ring_state(p, true, first_count, config.dx);
  r.right = ring_state(p, false, first_count, config.dx);
  std::printf(
      "rings (artificial stress %d) at t = %.4f s: ring velocities %.3f, %.3f m/s, "
      "largest pieces %zu/%zu, %zu/%zu particles, energy max/initial %.4f\n",
      artificial_stress, solver.time(), r.left.velocity_x, r.right.velocity_x, r.left.largest_piece,
      r.left.particles, r.right.largest_piece, r.right.particles, r.max_energy / r.initial_energy);
  return r;
}

constexpr double end_time = 0.01;  // [s] approach, contact and rebound

TEST(RubberRings, WithArtificialStressTheRingsBounceAndStayWhole) {
  const RunResult r = run(true, end_time);
  EXPECT_LT(r.left.velocity_x, 0.0);  // the left ring moves left again
  EXPECT_GT(r.right.velocity_x, 0.0);
  EXPECT_EQ(r.left.largest_piece, r.left.particles);
  EXPECT_EQ(r.right.largest_piece, r.right.particles);
  EXPECT_LT(r.max_energy, 1.01 * r.initial_energy);
  EXPECT_FALSE(r.stopped);
  EXPECT_TRUE(r.finite);
}

TEST(RubberRings, WithoutArtificialStressTheTensileInstabilityShows) {
  const RunResult r = run(false, end_time);
  EXPECT_TRUE(r.left.largest_piece < r.left.particles || r.right.largest_piece < r.right.particles)
      << "expected the rings to fragment without artificial stress";
  // Broken, but bounded: the run goes on (no failure), every value finite, the kinetic +
  // elastic energy never above its initial value (the artificial viscosity only dissipates).
  EXPECT_FALSE(r.stopped);
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.max_energy, 1.01 * r.initial_energy);
}

}  // namespace
}  // namespace cosim::sph
