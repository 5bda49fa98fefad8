// Stability: the forward-Euler bound is safe and not far from the true limit 2 / lambda_max (power
// iteration, here); a window above it is sub-stepped and stays bounded, one far above it is a
// numerical failure; and
// backward Euler at 1000x the bound keeps the discrete maximum principle on a non-obtuse mesh
// with lumped mass and a lumped contact term: every temperature within the data's bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/fem/assembly.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "fem_cases.hpp"

using namespace cosim::fem;
using namespace cosim::fem::testing;

namespace {

constexpr double cold = 300, hot_workpiece = 800;  // [K]

Case plate() {
  return make_case(structured_rectangle(1e-3, 1e-3, 16, 16), tungsten_carbide, {"top"}, cold,
                   {"bottom"});
}

// A contact with conductance hc on the bottom edges, lumped (no a-b coupling): a legitimate
// interface message whose H keeps the system an M-matrix.
cosim::coupling::WorkpieceToTool lumped_contact(const Case& c, double hc) {
  auto data = empty_interface_data(c.interface);
  const int bottom = c.mesh.require_group("bottom");
  for (std::size_t s = 0; s < c.interface.segment_count(); ++s) {
    if (c.mesh.boundary[s].group != bottom) continue;
    const std::uint32_t a = c.interface.segment_a[s], b = c.interface.segment_b[s];
    const double length = std::hypot(c.mesh.x[b] - c.mesh.x[a], c.mesh.y[b] - c.mesh.y[a]);
    data.contact_matrix_aa[s] = data.contact_matrix_bb[s] = hc * length / 2;
    data.weighted_temperature_a[s] = data.weighted_temperature_b[s] =
        hc * hot_workpiece * length / 2;
  }
  return data;
}

TimeOptions explicit_options(double dt) {
  return {TimeScheme::forward_euler, MassMatrix::lumped, LinearSolverKind::cg, dt};
}

// 2 / lambda_max of M_L^-1 A on the free nodes, by power iteration on M_L^-1/2 A M_L^-1/2,
// from the assembled K and the message's terms, independently of the solver. (Power iteration
// approaches lambda_max from below, so this is an upper estimate of the true limit.)
double power_iteration_limit(const Case& c, const cosim::coupling::WorkpieceToTool& data) {
  const auto& s = c.system;
  std::vector<double> A = s.stiffness;
  for (std::size_t k = 0; k < c.interface.segment_count(); ++k) {
    const std::uint32_t a = c.interface.segment_a[k], b = c.interface.segment_b[k];
    A[s.pattern.position(a, a)] += data.contact_matrix_aa[k];
    A[s.pattern.position(a, b)] += data.contact_matrix_ab[k];
    A[s.pattern.position(b, a)] += data.contact_matrix_ab[k];
    A[s.pattern.position(b, b)] += data.contact_matrix_bb[k];
  }
  const std::size_t n = c.mesh.node_count();
  std::vector<double> v(n), w(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = s.dirichlet[i] ? 0.0 : 1.0 + double(i % 7) / 7;
  double lambda = 0;
  for (int iteration = 0; iteration < 3000; ++iteration) {
    double norm = 0;
    for (double x : v) norm += x * x;
    norm = std::sqrt(norm);
    for (double& x : v) x /= norm;
    lambda = 0;
    for (std::size_t i = 0; i < n; ++i) {
      w[i] = 0;
      if (s.dirichlet[i]) continue;
      for (std::int32_t k = s.pattern.row_start[i]; k < s.pattern.row_start[i + 1]; ++k) {
        const std::size_t j = std::size_t(s.pattern.column[k]);
        if (!s.dirichlet[j]) w[i] += A[k] * v[j] / std::sqrt(s.lumped_mass[i] * s.lumped_mass[j]);
      }
      lambda += v[i] * w[i];
    }
    v.swap(w);
  }
  return 2 / lambda;
}

}  // namespace

TEST(Stability, ExplicitAboveTheBoundSubStepsAndStaysBounded) {
  const Case c = plate();
  const auto data = lumped_contact(c, 1e7);
  const double bound = explicit_bound(c, data);
  const double limit = power_iteration_limit(c, data);
  std::printf("forward-Euler bound %.6g s, power-iteration limit %.6g s\n", bound, limit);
  EXPECT_LE(bound, limit * (1 + 1e-9)) << "the bound must be safe";
  EXPECT_GE(bound, 0.5 * limit) << "the bound should not be needlessly small";

  // A window whose contact puts the bound below the step (the door let the step through with
  // full contact at the scene's hc; a particle's sums can exceed it a little): its steps are
  // taken in equal stable sub-steps, and the run stays within the data's bounds. At 3x the power
  // iteration's limit, a run of whole steps would grow without bound.
  const double dt = 3 * limit;
  ThermalSolver above(cosim::Backend::cpu(), c.mesh, c.system, c.interface, explicit_options(dt),
                      cold);
  above.set_interface_data(data);
  EXPECT_EQ(above.explicit_substeps(), std::size_t(std::ceil(dt / bound)));
  above.advance(2000);
  EXPECT_NEAR(above.time(), 2000 * dt, 1e-12 * 2000 * dt) << "the step stays the scene's";
  for (double t : above.temperature()) {
    ASSERT_GE(t, cold - 1e-6);
    ASSERT_LE(t, hot_workpiece + 1e-6);
  }
  // Without contact the bound is the mesh's alone: fewer sub-steps.
  above.set_interface_data(empty_interface_data(c.interface));
  EXPECT_LT(above.explicit_substeps(), std::size_t(std::ceil(dt / bound)));

  // Far too stiff for an explicit scheme (more than 1000 sub-steps): a numerical failure.
  ThermalSolver stiff(cosim::Backend::cpu(), c.mesh, c.system, c.interface,
                      explicit_options(2000 * bound), cold);
  try {
    stiff.set_interface_data(data);
    FAIL() << "a step of 2000x the bound was taken";
  } catch (const cosim::NumericalError& error) {
    EXPECT_NE(std::string(error.what()).find("numerical failure"), std::string::npos)
        << error.what();
  }
  // Just below the bound: one step a step, bounded.
  ThermalSolver below(cosim::Backend::cpu(), c.mesh, c.system, c.interface,
                      explicit_options(bound * 0.999), cold);
  below.set_interface_data(data);
  EXPECT_EQ(below.explicit_substeps(), 1u);
  below.advance(4000);
  for (double t : below.temperature()) {
    EXPECT_GE(t, cold - 1e-6);
    EXPECT_LE(t, hot_workpiece + 1e-6);
  }
}

// The door's data (explicit_bound.hpp): every contact edge in full contact at hc by the exact P1
// integrals (H_ab included). Its Gershgorin bound is safe against the power iteration's limit.
TEST(Stability, ExplicitBoundWithFullConsistentContactIsSafe) {
  const Case c = plate();
  auto data = empty_interface_data(c.interface);
  add_prescribed_contact(c.mesh, c.interface, c.mesh.require_group("bottom"), 1e8, hot_workpiece,
                         0.0, data);
  const double bound = explicit_bound(c, data), limit = power_iteration_limit(c, data);
  std::printf("full contact at 1e8: bound %.6g s, power-iteration limit %.6g s\n", bound, limit);
  EXPECT_LE(bound, limit * (1 + 1e-9));
  EXPECT_GE(bound, 0.5 * limit);
  EXPECT_LT(bound, explicit_bound(c, lumped_contact(c, 1e7))) << "a stiffer contact";
}

class ImplicitMaximumPrinciple : public ::testing::TestWithParam<LinearSolverKind> {};

TEST_P(ImplicitMaximumPrinciple, BackwardEulerAt1000TimesTheBoundStaysWithinTheData) {
  const Case c = plate();
  const auto data = lumped_contact(c, 1e7);
  const double dt = 1000 * explicit_bound(c, data);
  TimeOptions options{TimeScheme::backward_euler, MassMatrix::lumped, GetParam(), dt};
  options.cg_tolerance = 1e-14;
  ThermalSolver solver(cosim::Backend::cpu(), c.mesh, c.system, c.interface, options, cold);
  solver.set_interface_data(data);
  double highest = cold;
  for (int step = 0; step < 50; ++step) {
    solver.advance(1);
    for (double t : solver.temperature()) {
      ASSERT_GE(t, cold - 1e-9) << "step " << step;
      ASSERT_LE(t, hot_workpiece + 1e-9) << "step " << step;
      highest = std::max(highest, t);
    }
  }
  EXPECT_GT(highest, 0.5 * (cold + hot_workpiece)) << "the plate should have heated";
}

INSTANTIATE_TEST_SUITE_P(Solvers, ImplicitMaximumPrinciple,
                         ::testing::Values(LinearSolverKind::cg, LinearSolverKind::direct),
                         [](const auto& info) {
                           return std::string(info.param == LinearSolverKind::cg ? "cg" : "direct");
                         });
