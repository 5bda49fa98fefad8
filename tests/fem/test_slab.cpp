// A slab with one Robin face (h, T_inf) and one insulated face against the analytic series
//   theta(x, Fo) = sum_n C_n exp(-lambda_n^2 Fo) cos(lambda_n x / L),  lambda_n tan lambda_n = Bi,
//   C_n = 4 sin lambda_n / (2 lambda_n + sin 2 lambda_n),
// for Bi = 0.1, 1, 100 (a thin strip, insulated along its length, so the problem is 1D).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "fem_cases.hpp"

using namespace cosim::fem;
using namespace cosim::fem::testing;

namespace {

constexpr double length = 1e-3, thickness = 0.1e-3;  // [m]
constexpr double ambient = 300, initial = 400;       // [K]

// The n-th root of lambda tan lambda = Bi, in ((n - 1) pi, (n - 1) pi + pi / 2), by bisection.
double eigenvalue(int n, double biot) {
  double lo = (n - 1) * std::numbers::pi, hi = lo + std::numbers::pi / 2;
  auto f = [biot](double l) { return l * std::sin(l) - biot * std::cos(l); };
  lo += 1e-15;
  hi -= 1e-15;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(lo) * f(mid) <= 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

struct SlabSeries {
  std::vector<double> lambda, coefficient;
  explicit SlabSeries(double biot) {
    for (int n = 1; n <= 200; ++n) {
      const double l = eigenvalue(n, biot);
      lambda.push_back(l);
      coefficient.push_back(4 * std::sin(l) / (2 * l + std::sin(2 * l)));
    }
  }
  double operator()(double x, double fourier) const {
    double theta = 0;
    for (std::size_t n = 0; n < lambda.size(); ++n)
      theta += coefficient[n] * std::exp(-lambda[n] * lambda[n] * fourier) *
               std::cos(lambda[n] * x / length);
    return ambient + (initial - ambient) * theta;
  }
};

// Largest nodal error over the Fourier numbers checked, relative to T_initial - T_inf.
double slab_error(double biot, int nx) {
  const double k = tungsten_carbide.conductivity;
  const double alpha = k / (tungsten_carbide.density * tungsten_carbide.specific_heat);
  const Case c = make_case(structured_rectangle(length, thickness, nx, 2), tungsten_carbide, {},
                           ambient, {}, {"right"}, biot * k / length, ambient);
  const double time_scale = length * length / alpha;  // Fo = 1 [s]
  const int steps_per_unit_fo = 2000;
  TimeOptions be{TimeScheme::backward_euler, MassMatrix::consistent, LinearSolverKind::direct,
                 0.5 * time_scale / steps_per_unit_fo};
  ThermalSolver start(cosim::Backend::cpu(), c.mesh, c.system, c.interface, be, initial);
  start.advance(4);  // Rannacher start: the initial jump at the Robin face excites stiff modes
  TimeOptions cn = be;
  cn.scheme = TimeScheme::crank_nicolson;
  cn.time_step = time_scale / steps_per_unit_fo;
  ThermalSolver solver(cosim::Backend::cpu(), c.mesh, c.system, c.interface, cn, initial);
  solver.set_temperature(start.temperature());
  const SlabSeries series(biot);
  double worst = 0;
  int done = 2;  // four half steps
  for (double fourier : {0.05, 0.2, 0.5, 1.0}) {
    const int target = int(std::lround(fourier * steps_per_unit_fo));
    solver.advance(std::size_t(target - done));
    done = target;
    const auto T = solver.temperature();
    for (std::size_t i = 0; i < T.size(); ++i)
      worst = std::max(worst, std::abs(T[i] - series(c.mesh.x[i], fourier)));
  }
  return worst / (initial - ambient);
}

}  // namespace

class RobinSlab : public ::testing::TestWithParam<double> {};

TEST_P(RobinSlab, MatchesTheSeriesAndConverges) {
  const double biot = GetParam();
  const double coarse = slab_error(biot, 40), fine = slab_error(biot, 80);
  std::printf("Bi = %g: max relative error %.3e (40 cells) -> %.3e (80 cells), order %.2f\n", biot,
              coarse, fine, std::log2(coarse / fine));
  // P1 in space, second order (CN in time with a step too small to matter): checked by the
  // error's level and by its rate under refinement (measured 1.78 to 1.95: the early Fo = 0.05
  // profile is still pre-asymptotic on 40 cells).
  EXPECT_LT(fine, 1e-4);
  EXPECT_GT(std::log2(coarse / fine), 1.7);
}

INSTANTIATE_TEST_SUITE_P(Biot, RobinSlab, ::testing::Values(0.1, 1.0, 100.0), [](const auto& info) {
  return "Bi_" + std::to_string(int(info.param * 10)) + "_tenths";
});
