// Heat conduction in a square block with Dirichlet edges (Brookshaw Laplacian) against the
// analytic double Fourier series; the error falls with dx at first order (asserted).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

constexpr double side = 1e-3;             // [m] block [0, L]^2
constexpr double edge_temperature = 300;  // [K]
constexpr double initial_temperature = 400;

// T(x, y, t) for T = T0 on the edges and T1 inside at t = 0.
double series(double x, double y, double diffusivity, double t) {
  double sum = 0;
  for (int m = 1; m < 200; m += 2)
    for (int n = 1; n < 200; n += 2)
      sum += 16 / (M_PI * M_PI * m * n) * std::sin(m * M_PI * x / side) *
             std::sin(n * M_PI * y / side) *
             std::exp(-diffusivity * M_PI * M_PI * (m * m + n * n) * t / (side * side));
  return edge_temperature + (initial_temperature - edge_temperature) * sum;
}

std::string scene(int cells, double end) {
  const double dx = side / cells, ghost = 3 * dx;  // 2h = 3 dx of fixed particles outside
  return "name = \"heat block\"\n[sph]\ndx = " + testing::number(dx) +
         "\n[sph.time]\nend = " + testing::number(end) +
         "\nthermal_safety = 0.5\n"
         "[sph.domain]\nmin = [" +
         testing::number(-2 * ghost) + ", " + testing::number(-2 * ghost) + "]\nmax = [" +
         testing::number(side + 2 * ghost) + ", " + testing::number(side + 2 * ghost) +
         "]\n[sph.material]\n[sph.heat_conduction]\n"
         "[[sph.body]]\nshape = \"rectangle\"\nmin = [" +
         testing::number(-ghost) + ", " + testing::number(-ghost) + "]\nmax = [" +
         testing::number(side + ghost) + ", " + testing::number(side + ghost) +
         "]\ntemperature = 400\n"
         "[[sph.boundary]]\ntemperature = 300\n[sph.boundary.region]\nmin = [" +
         testing::number(0.5 * dx) + ", " + testing::number(0.5 * dx) + "]\nmax = [" +
         testing::number(side - 0.5 * dx) + ", " + testing::number(side - 0.5 * dx) +
         "]\noutside = true\n";
}

// RMS error over the interior particles at t = 0.02 L^2 / alpha.
double rms_error(int cells) {
  const Config probe = testing::config_from(scene(cells, 1));
  const double diffusivity =
      probe.material.conductivity / (probe.material.density * probe.material.specific_heat);
  const double end = 0.02 * side * side / diffusivity;
  Solver<double> solver(testing::config_from(scene(cells, end)), Backend::cpu());
  solver.advance_to(end);
  EXPECT_NEAR(solver.time(), end, 1e-12 * end);
  const HostParticles p = solver.to_host();
  double sum = 0;
  int count = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & fixed_temperature_flag) continue;
    const double e = p.temperature[i] - series(p.x[i], p.y[i], diffusivity, end);
    sum += e * e;
    ++count;
  }
  EXPECT_EQ(count, (cells - 1) * (cells - 1));
  return std::sqrt(sum / count) / (initial_temperature - edge_temperature);
}

TEST(HeatConduction, BlockWithDirichletEdgesConvergesToTheSeries) {
  const double e1 = rms_error(10), e2 = rms_error(20), e3 = rms_error(40);
  const double rate1 = std::log2(e1 / e2), rate2 = std::log2(e2 / e3);
  std::printf(
      "heat block: RMS error / (T1 - T0) = %.4e, %.4e, %.4e at L/dx = 10, 20, 40; "
      "observed order %.2f, %.2f\n",
      e1, e2, e3, rate1, rate2);
  // Expected order 1: the fixed-temperature particles beyond the edge hold T0, so the field the
  // Brookshaw sum sees has a kink at the edge, which shifts the effective boundary by O(dx)
  // (docs/sph.md). The interior operator has a dx-independent bias of -0.48% on the lattice
  // (h = 1.5 dx), below the boundary error at these resolutions.
  EXPECT_LT(e3, 0.01);
  EXPECT_GT(rate1, 0.8);
  EXPECT_GT(rate2, 0.8);
  EXPECT_LT(rate1, 1.3);
  EXPECT_LT(rate2, 1.3);
}

}  // namespace
}  // namespace cosim::sph
