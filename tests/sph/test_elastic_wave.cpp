// A plane longitudinal (P) wave in an elastic block: the speed of the right-running pulse
// against the analytic c_p = sqrt((K + 4G/3) / rho0) of plane strain, within 3%.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

constexpr double dx = 1e-4;  // [m]
constexpr double width = 150 * dx, height = 120 * dx;
constexpr double start = 60 * dx, pulse = 12 * dx;  // Gaussian vx = V exp(-((x - x0) / w)^2)

std::string scene() {
  using testing::number;
  return "name = \"p-wave\"\n[sph]\ndx = " + number(dx) +
         "\n[sph.time]\nend = 1.0\ncheck_interval = 10\n"
         "[sph.domain]\nmin = [-0.005, -0.005]\nmax = [0.02, 0.02]\n"
         "[sph.material]\n[sph.mechanics]\n"
         "[[sph.body]]\nshape = \"rectangle\"\nmin = [0, 0]\nmax = [" +
         number(width) + ", " + number(height) + "]\n";
}

// The x of the largest vx right of the start along the middle row (parabola through the top 3).
double peak_position(const HostParticles& p) {
  std::vector<std::pair<double, double>> row;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (std::abs(p.y[i] - 0.5 * height) < 0.5 * dx && p.x[i] > start)
      row.push_back({p.x[i], p.vx[i]});
  std::sort(row.begin(), row.end());
  std::size_t k = 1;
  for (std::size_t i = 1; i + 1 < row.size(); ++i)
    if (row[i].second > row[k].second) k = i;
  const double a = row[k - 1].second, b = row[k].second, c = row[k + 1].second;
  const double shift = 0.5 * (a - c) / (a - 2 * b + c);
  return row[k].first + shift * (row[k + 1].first - row[k].first);
}

TEST(ElasticWave, LongitudinalPulseTravelsAtThePlaneStrainWaveSpeed) {
  Config config = testing::config_from(scene());
  const double c0 = config.material.sound_speed();
  const double cp =
      std::sqrt((config.material.bulk_modulus() + 4.0 / 3.0 * config.material.shear_modulus()) /
                config.material.density);
  // The Gaussian velocity pulse is given as one impulse through the external-load hook (the
  // contact seam) on the first step; it splits into two halves running at +-c_p. A pulse of
  // 12 dx keeps the SPH dispersion small (8 dx: 2% slow, 14 dx: 0.5% fast from the lattice
  // gradient sum of 1.0067, docs/sph.md).
  Solver<double> solver(config, Backend::cpu());
  const double amplitude = 1e-4 * c0;
  bool applied = false;
  solver.set_external_load_hook(
      [&](const ParticleView<double>& view, const ExternalLoads<double>& loads, double, double dt) {
        if (applied) return;
        applied = true;  // one impulse: force = m dv / dt on the first step (CPU pointers here)
        for (std::size_t i = 0; i < view.count; ++i) {
          const double s = (view.x[i] - start) / pulse;
          loads.force_x[i] = view.mass[i] * amplitude * std::exp(-s * s) / dt;
        }
      });
  solver.step();
  const double t0 = solver.time();
  const double t1 = t0 + 20 * dx / cp, t2 = t0 + 50 * dx / cp;
  solver.advance_to(t1);
  const double x1 = peak_position(solver.to_host());
  solver.advance_to(t2);
  const double x2 = peak_position(solver.to_host());
  const double speed = (x2 - x1) / (t2 - t1);
  std::printf("P-wave: measured %.2f m/s, analytic %.2f m/s (ratio %.4f), c0 = %.2f m/s\n", speed,
              cp, speed / cp, c0);
  EXPECT_NEAR(speed / cp, 1.0, 0.03);
}

}  // namespace
}  // namespace cosim::sph
