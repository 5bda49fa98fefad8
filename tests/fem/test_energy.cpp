// Energy with insulated faces: the heat stored in the tool, int rho cp (T - T0) (lumped
// quadrature, computed here from the triangle areas), equals the heat put in through the
// contact faces, summed here from the interface data and the boundary temperatures of every
// step, to 1e-10 relative; for forward Euler, backward Euler (direct) and Crank-Nicolson (CG).
#include <gtest/gtest.h>

#include <cmath>

#include "cosim/core/backend.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "fem_cases.hpp"

using namespace cosim::fem;
using namespace cosim::fem::testing;

namespace {

constexpr double start_temperature = 300;  // [K]

}  // namespace

class EnergyBalance : public ::testing::TestWithParam<TimeScheme> {};

TEST_P(EnergyBalance, StoredHeatEqualsContactHeat) {
  // An unstructured-looking mesh is not needed: the balance is exact on any mesh.
  const Case c = make_case(structured_rectangle(1e-3, 0.6e-3, 20, 12), tungsten_carbide, {},
                           start_temperature, {"bottom", "left"});
  auto data = empty_interface_data(c.interface);
  add_prescribed_contact(c.mesh, c.interface, c.mesh.require_group("bottom"), 1e6, 900, 1e7, data);
  add_prescribed_contact(c.mesh, c.interface, c.mesh.require_group("left"), 3e5, 700, 0, data);
  TimeOptions options{GetParam(), MassMatrix::consistent, LinearSolverKind::cg, 0};
  if (GetParam() == TimeScheme::forward_euler) options.mass = MassMatrix::lumped;
  if (GetParam() == TimeScheme::backward_euler) options.solver = LinearSolverKind::direct;
  options.cg_tolerance = 1e-15;
  options.time_step =
      0.9 * explicit_bound(c, data) * (GetParam() == TimeScheme::forward_euler ? 1 : 20);
  ThermalSolver solver(cosim::Backend::cpu(), c.mesh, c.system, c.interface, options,
                       start_temperature);
  solver.set_interface_data(data);
  const double theta = theta_of(GetParam());
  double heat_in = 0;
  std::vector<double> before = solver.temperature();
  for (int step = 0; step < 300; ++step) {
    solver.advance(1);
    const std::vector<double> after = solver.temperature();
    heat_in += options.time_step * ((1 - theta) * contact_heat_rate(c, data, before) +
                                    theta * contact_heat_rate(c, data, after));
    before = after;
  }
  const double stored = stored_heat(c, tungsten_carbide, before, start_temperature);
  EXPECT_GT(stored, 0);
  EXPECT_NEAR(stored, heat_in, 1e-10 * std::abs(heat_in)) << "stored " << stored << " J/m";
  EXPECT_NEAR(solver.take_heat_in(), heat_in, 1e-12 * std::abs(heat_in));
  const double capacity_total =
      tungsten_carbide.density * tungsten_carbide.specific_heat * 1e-3 * 0.6e-3;
  EXPECT_NEAR(solver.internal_energy() - capacity_total * start_temperature, stored,
              1e-10 * std::abs(heat_in));
}

INSTANTIATE_TEST_SUITE_P(Schemes, EnergyBalance,
                         ::testing::Values(TimeScheme::forward_euler, TimeScheme::backward_euler,
                                           TimeScheme::crank_nicolson),
                         [](const auto& info) { return std::string(to_string(info.param)); });
