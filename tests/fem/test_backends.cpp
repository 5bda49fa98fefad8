// The paper's Appendix A1 IBVP, rebuilt (its figure's geometry and boundary values did not
// survive text extraction): a 10 mm WC square, bottom edge held at 500 K, the other edges
// insulated, 300 K initially, forward Euler with lumped mass, dt = 1 ms, node A the top-left
// corner. Each backend is compared over 1,000 steps with a plain serial loop written here
// (T += dt / m (F - A T), from the assembled K), to 1e-12 relative; and Crank-Nicolson by PCG
// on each backend with the CPU's direct solve, to the CG tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "backend_params.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "fem_cases.hpp"

using namespace cosim::fem;
using namespace cosim::fem::testing;

namespace {

constexpr double side = 10e-3, initial = 300, heated = 500;

Case a1_case() {
  Case c =
      make_case(structured_rectangle(side, side, 20, 20), tungsten_carbide, {"bottom"}, heated, {});
  return c;
}

std::size_t node_a(const Case& c) {
  for (std::size_t i = 0; i < c.mesh.node_count(); ++i)
    if (c.mesh.x[i] == 0 && c.mesh.y[i] == side) return i;
  return 0;
}

}  // namespace

class A1Backends : public cosim::testing::OnEachBackend {};

TEST_P(A1Backends, ForwardEulerMatchesASerialLoopTo1e12) {
  COSIM_SKIP_WITHOUT_GPU();
  const Case c = a1_case();
  const double dt = 1e-3;
  TimeOptions options{TimeScheme::forward_euler, MassMatrix::lumped, LinearSolverKind::cg, dt};
  ThermalSolver solver(backend(), c.mesh, c.system, c.interface, options, initial);
  solver.advance(1000);
  const std::vector<double> T = solver.temperature();

  // Serial reference.
  const auto& s = c.system;
  std::vector<double> ref(c.mesh.node_count(), initial), next(ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i)
    if (s.dirichlet[i]) ref[i] = heated;
  for (int step = 0; step < 1000; ++step) {
    for (std::size_t i = 0; i < ref.size(); ++i) {
      if (s.dirichlet[i]) {
        next[i] = heated;
        continue;
      }
      double flux = 0;
      for (std::int32_t k = s.pattern.row_start[i]; k < s.pattern.row_start[i + 1]; ++k)
        flux -= s.stiffness[k] * ref[s.pattern.column[k]];
      next[i] = ref[i] + dt * flux / s.lumped_mass[i];
    }
    ref.swap(next);
  }
  EXPECT_LT(max_relative_difference(T, ref), 1e-12);
  const std::size_t a = node_a(c);
  EXPECT_GT(T[a], initial + 1e-3) << "node A should have warmed after 1 s";
  std::printf("%s: node A at t = 1 s: %.9f K (serial %.9f K)\n", backend().description().c_str(),
              T[a], ref[a]);
}

TEST_P(A1Backends, CrankNicolsonByCgMatchesTheDirectSolve) {
  COSIM_SKIP_WITHOUT_GPU();
  const Case c = a1_case();
  TimeOptions cg{TimeScheme::crank_nicolson, MassMatrix::consistent, LinearSolverKind::cg, 20e-3};
  cg.cg_tolerance = 1e-12;
  TimeOptions direct = cg;
  direct.solver = LinearSolverKind::direct;
  ThermalSolver on_backend(backend(), c.mesh, c.system, c.interface, cg, initial);
  ThermalSolver reference(cosim::Backend::cpu(), c.mesh, c.system, c.interface, direct, initial);
  on_backend.advance(100);
  reference.advance(100);
  EXPECT_LT(max_relative_difference(on_backend.temperature(), reference.temperature()), 1e-10);
  EXPECT_GT(on_backend.linear_iterations(), 0u);
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(A1Backends);

// A plate with a prescribed contact on two faces (so the contact gather maps and the heat books
// run on the backend; a structured mesh, so the GPU machine needs no gmsh): forward Euler over
// 1,001 steps agrees with the CPU backend to 1e-12 relative, and so do the heat books;
// backward Euler by PCG to the CG tolerance.
class ContactBackends : public cosim::testing::OnEachBackend {};

TEST_P(ContactBackends, ContactRunsAgreeWithTheCpu) {
  COSIM_SKIP_WITHOUT_GPU();
  if (GetParam() == cosim::BackendKind::cpu)
    GTEST_SKIP() << "compares a GPU with the CPU: nothing to compare on the CPU itself";
  Case c = make_case(structured_rectangle(1e-3, 0.8e-3, 40, 32), tungsten_carbide, {"top"}, initial,
                     {"bottom", "left"});
  auto data = empty_interface_data(c.interface);
  for (const char* group : {"bottom", "left"})
    add_prescribed_contact(c.mesh, c.interface, c.mesh.require_group(group), 1e6, 900, 2e7, data);
  const double bound = explicit_bound(c, data);
  for (TimeScheme scheme : {TimeScheme::forward_euler, TimeScheme::backward_euler}) {
    TimeOptions options{scheme, MassMatrix::lumped, LinearSolverKind::cg,
                        scheme == TimeScheme::forward_euler ? 0.9 * bound : 50 * bound};
    options.cg_tolerance = 1e-13;
    ThermalSolver on_backend(backend(), c.mesh, c.system, c.interface, options, initial);
    ThermalSolver on_cpu(cosim::Backend::cpu(), c.mesh, c.system, c.interface, options, initial);
    on_backend.set_interface_data(data);
    on_cpu.set_interface_data(data);
    const std::size_t steps = scheme == TimeScheme::forward_euler ? 1001 : 50;  // odd: both paths
    on_backend.advance(steps);
    on_cpu.advance(steps);
    const double tolerance = scheme == TimeScheme::forward_euler ? 1e-12 : 1e-10;
    EXPECT_LT(max_relative_difference(on_backend.temperature(), on_cpu.temperature()), tolerance)
        << to_string(scheme);
    const double heat_cpu = on_cpu.take_heat_in();
    EXPECT_NEAR(on_backend.take_heat_in(), heat_cpu, tolerance * std::abs(heat_cpu))
        << to_string(scheme);
    EXPECT_GT(heat_cpu, 0.0);
  }
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(ContactBackends);
