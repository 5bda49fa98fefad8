// A rectangle with Dirichlet edges against the analytic double Fourier series: P1 L2 error of
// order 2 in h, and time order 1 (backward Euler) and 2 (Crank-Nicolson), each measured from
// three refinements and asserted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "cosim/core/backend.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "fem_cases.hpp"

using namespace cosim::fem;
using namespace cosim::fem::testing;
using std::numbers::pi;

namespace {

constexpr double width = 1e-3, height = 0.8e-3;                      // [m]
constexpr double wall_temperature = 300, initial_temperature = 400;  // [K]

double diffusivity() {
  return tungsten_carbide.conductivity /
         (tungsten_carbide.density * tungsten_carbide.specific_heat);
}

// T = T_wall + (T_0 - T_wall) sum_{m,n odd} 16 / (pi^2 m n) sin(m pi x / a) sin(n pi y / b)
//     exp(-alpha pi^2 (m^2 / a^2 + n^2 / b^2) t)
double fourier_series(double x, double y, double t) {
  double sum = 0;
  for (int m = 1; m <= 61; m += 2)
    for (int n = 1; n <= 61; n += 2)
      sum += 16.0 / (pi * pi * m * n) * std::sin(m * pi * x / width) *
             std::sin(n * pi * y / height) *
             std::exp(-diffusivity() * pi * pi *
                      (m * m / (width * width) + n * n / (height * height)) * t);
  return wall_temperature + (initial_temperature - wall_temperature) * sum;
}

Case rectangle(int nx, int ny, bool alternate = true) {
  return make_case(structured_rectangle(width, height, nx, ny, alternate), tungsten_carbide,
                   {"bottom", "right", "top", "left"}, wall_temperature, {});
}

// Runs to `end` with `steps` steps: Crank-Nicolson after four backward-Euler half steps
// (Rannacher's start, which damps the stiff modes the uniform initial data excite).
std::vector<double> rannacher(const Case& c, MassMatrix mass, std::vector<double> initial,
                              double end, int steps) {
  const double dt = end / steps;
  TimeOptions be{TimeScheme::backward_euler, mass, LinearSolverKind::direct, dt / 2};
  ThermalSolver start(cosim::Backend::cpu(), c.mesh, c.system, c.interface, be, wall_temperature);
  start.set_temperature(initial);
  start.advance(4);
  TimeOptions cn{TimeScheme::crank_nicolson, mass, LinearSolverKind::direct, dt};
  ThermalSolver rest(cosim::Backend::cpu(), c.mesh, c.system, c.interface, cn, wall_temperature);
  rest.set_temperature(start.temperature());
  rest.advance(std::size_t(steps - 2));
  return rest.temperature();
}

}  // namespace

TEST(RectangleFourier, SpatialL2ErrorIsSecondOrder) {
  const double end = 0.05 * width * width / diffusivity();  // [s]
  std::vector<double> errors;
  for (int refinement : {1, 2, 4}) {
    const Case c = rectangle(10 * refinement, 8 * refinement);
    const auto initial = l2_projection(
        c, [](double, double) { return initial_temperature; }, wall_temperature);
    const auto T = rannacher(c, MassMatrix::consistent, initial, end, 400);
    errors.push_back(
        l2_error(c.mesh, T, [&](double x, double y) { return fourier_series(x, y, end); }));
  }
  for (std::size_t k = 1; k < errors.size(); ++k) {
    const double order = std::log2(errors[k - 1] / errors[k]);
    std::printf("space: L2 error %.4e -> %.4e K m, order %.3f\n", errors[k - 1], errors[k], order);
    EXPECT_NEAR(order, 2.0, 0.15) << "L2 errors " << errors[k - 1] << " -> " << errors[k] << " K m";
  }
}

// Time order: the initial temperature is the series' first term, sampled at the nodes of a mesh
// whose diagonals all run one way; there, with the lumped mass, the sampled sine is an exact
// eigenvector of the semi-discrete problem, with the known eigenvalue
//   mu = alpha (4 / hx^2 sin^2(pi hx / 2a) + 4 / hy^2 sin^2(pi hy / 2b)),
// so the semi-discrete solution is that sine times exp(-mu t): the time error alone is measured.
class RectangleTimeOrder : public ::testing::TestWithParam<TimeScheme> {};

TEST_P(RectangleTimeOrder, MatchesTheSchemesOrder) {
  const int nx = 20, ny = 16;
  const Case c = rectangle(nx, ny, false);
  const double hx = width / nx, hy = height / ny;
  const double mu = diffusivity() * (4 / (hx * hx) * std::pow(std::sin(pi * hx / (2 * width)), 2) +
                                     4 / (hy * hy) * std::pow(std::sin(pi * hy / (2 * height)), 2));
  auto mode = [&](double x, double y) {
    return (initial_temperature - wall_temperature) * std::sin(pi * x / width) *
           std::sin(pi * y / height);
  };
  std::vector<double> initial(c.mesh.node_count());
  for (std::size_t i = 0; i < initial.size(); ++i)
    initial[i] = wall_temperature + mode(c.mesh.x[i], c.mesh.y[i]);
  const double end = 1.0 / mu;  // one e-folding of the mode [s]
  std::vector<double> errors;
  for (int steps : {10, 20, 40, 80}) {
    TimeOptions options{GetParam(), MassMatrix::lumped, LinearSolverKind::cg, end / steps};
    options.cg_tolerance = 1e-14;
    ThermalSolver solver(cosim::Backend::cpu(), c.mesh, c.system, c.interface, options,
                         wall_temperature);
    solver.set_temperature(initial);
    solver.advance(std::size_t(steps));
    const auto T = solver.temperature();
    double error = 0;
    for (std::size_t i = 0; i < T.size(); ++i)
      error = std::max(error, std::abs(T[i] - (wall_temperature + mode(c.mesh.x[i], c.mesh.y[i]) *
                                                                      std::exp(-mu * end))));
    errors.push_back(error);
  }
  const double expected = GetParam() == TimeScheme::backward_euler ? 1.0 : 2.0;
  for (std::size_t k = 1; k < errors.size(); ++k) {
    const double order = std::log2(errors[k - 1] / errors[k]);
    std::printf("%s: max error %.4e -> %.4e K, order %.3f\n", to_string(GetParam()), errors[k - 1],
                errors[k], order);
    EXPECT_NEAR(order, expected, 0.1)
        << "max errors " << errors[k - 1] << " -> " << errors[k] << " K";
  }
}

INSTANTIATE_TEST_SUITE_P(Schemes, RectangleTimeOrder,
                         ::testing::Values(TimeScheme::backward_euler, TimeScheme::crank_nicolson),
                         [](const auto& info) { return std::string(to_string(info.param)); });
