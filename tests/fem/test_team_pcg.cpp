// The team CG (team_pcg.hpp: the whole CG loop and every implicit step of an advance in one
// launch) against Eigen's sparse Cholesky on the paper's tool mesh (2,716 nodes: more rows than
// the 1,024 threads of a block), on each backend; the multi-kernel PCG likewise; the iteration
// limit reported as a NumericalError naming the residual; and the Team sums against exact
// integers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>

#include "backend_params.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/team.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "fem_cases.hpp"

using namespace cosim::fem;
using namespace cosim::fem::testing;

namespace {

// The paper's tool mesh with contact heating on the rake face and the edge.
std::optional<Case> paper_tool(cosim::coupling::WorkpieceToTool& data) {
  std::optional<cosim::fem::TriangleMesh> mesh = paper_tool_mesh();
  if (!mesh) return std::nullopt;
  Case c = make_case(std::move(*mesh), tungsten_carbide, {"top", "back"}, 300,
                     {"rake", "edge", "flank"});
  data = empty_interface_data(c.interface);
  for (const char* group : {"rake", "edge"})
    add_prescribed_contact(c.mesh, c.interface, c.mesh.require_group(group), 1e6, 900, 2e7, data);
  return c;
}

enum class Path { team, multi_kernel };

}  // namespace

class TeamPcg : public cosim::testing::OnEachBackend {};

// Crank-Nicolson at 100x the explicit bound with contact heating, 20 steps, CG at the scene's
// default tolerance 1e-12: each CG path on the backend against the Cholesky solve on the CPU.
// The solutions differ by at most cond * 1e-12 per step; 1e-10 of the temperature is asserted
// (measured: 2.5e-11 on the CPU, both paths).
TEST_P(TeamPcg, MatchesTheDirectSolveOnThePaperToolMesh) {
  COSIM_SKIP_WITHOUT_GPU();
  cosim::coupling::WorkpieceToTool data;
  const std::optional<Case> c = paper_tool(data);
  if (!c) GTEST_SKIP() << "no gmsh and no cached tool mesh (COSIM_MESH_CACHE)";
  ASSERT_GT(c->mesh.node_count(), cosim::team_max_threads) << "the system must exceed one block";
  const double dt = 100 * explicit_bound(*c, data);
  TimeOptions direct{TimeScheme::crank_nicolson, MassMatrix::consistent, LinearSolverKind::direct,
                     dt};
  ThermalSolver reference(cosim::Backend::cpu(), c->mesh, c->system, c->interface, direct, 300);
  reference.set_interface_data(data);
  reference.advance(20);
  const double reference_heat = reference.take_heat_in();
  for (Path path : {Path::team, Path::multi_kernel}) {
    TimeOptions cg = direct;
    cg.solver = LinearSolverKind::cg;
    cg.cg_tolerance = 1e-12;
    cg.cg_team_max_rows = path == Path::team ? c->mesh.node_count() : 0;
    ThermalSolver solver(backend(), c->mesh, c->system, c->interface, cg, 300);
    solver.set_interface_data(data);
    solver.advance(5);  // one launch of 5 steps, then steps one call at a time
    for (int k = 0; k < 15; ++k) solver.advance(1);
    const double difference =
        max_relative_difference(solver.temperature(), reference.temperature());
    const char* name = path == Path::team ? "team" : "multi-kernel";
    EXPECT_LT(difference, 1e-10) << name;
    EXPECT_NEAR(solver.take_heat_in(), reference_heat, 1e-10 * std::abs(reference_heat)) << name;
    EXPECT_EQ(solver.steps_done(), 20u);
    const double per_step = double(solver.linear_iterations()) / 20;
    EXPECT_GT(per_step, 1.0) << name;
    std::printf(
        "%s, %s CG: %zu nodes, %.1f CG iterations per step, max |T - T_direct| / max T "
        "= %.2e\n",
        backend().description().c_str(), name, c->mesh.node_count(), per_step, difference);
  }
  const std::vector<double> T = reference.temperature();
  const double max_t = *std::max_element(T.begin(), T.end());
  EXPECT_GT(max_t, 300.5) << "the contact should have heated the tool";
}

// Too few iterations allowed: a NumericalError naming the relative residual and the limit, on
// both CG paths; steps before the failed one are kept.
TEST_P(TeamPcg, IterationLimitIsANumericalErrorNamingTheResidual) {
  COSIM_SKIP_WITHOUT_GPU();
  Case c = make_case(structured_rectangle(1e-3, 0.8e-3, 40, 32), tungsten_carbide, {"top"}, 300,
                     {"bottom", "left"});
  auto data = empty_interface_data(c.interface);
  for (const char* group : {"bottom", "left"})
    add_prescribed_contact(c.mesh, c.interface, c.mesh.require_group(group), 1e6, 900, 2e7, data);
  ASSERT_GT(c.mesh.node_count(), cosim::team_max_threads);
  for (Path path : {Path::team, Path::multi_kernel}) {
    TimeOptions options{TimeScheme::backward_euler, MassMatrix::lumped, LinearSolverKind::cg,
                        1000 * explicit_bound(c, data)};
    options.cg_max_iterations = 4;
    options.cg_team_max_rows = path == Path::team ? c.mesh.node_count() : 0;
    ThermalSolver solver(backend(), c.mesh, c.system, c.interface, options, 300);
    solver.set_interface_data(data);
    try {
      solver.advance(3);
      ADD_FAILURE() << "4 CG iterations at 1000x the explicit bound should not reach 1e-12";
    } catch (const cosim::NumericalError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find("did not converge"), std::string::npos) << message;
      EXPECT_NE(message.find("relative residual"), std::string::npos) << message;
      EXPECT_NE(message.find("limit 4"), std::string::npos) << message;
      // Engineering notation: the tolerance 1e-12 is not "0.000000".
      EXPECT_NE(message.find("(tolerance 1.000e-12, limit 4)"), std::string::npos) << message;
    }
  }
}

// Team sums of integers (exact in double) of every size class: below one warp, not a multiple of
// the block, larger than the CPU's serial limit; two sums at once; the same total on every thread.
TEST_P(TeamPcg, TeamSumsAreExactAndTheSameOnEveryThread) {
  COSIM_SKIP_WITHOUT_GPU();
  const cosim::Backend b = backend();
  for (std::size_t n : {std::size_t(1), std::size_t(31), std::size_t(1000), std::size_t(2716),
                        std::size_t(100003)}) {
    cosim::DeviceArray<double> values(b, n), out(b, 2 * cosim::team_max_threads);
    double* v = values.data();
    double* o = out.data();
    out.set_zero();
    cosim::run_team(b, cosim::team_max_threads, 0, [=] COSIM_LAMBDA(cosim::Team & team) {
      team.for_each(n, [&](std::size_t i) { v[i] = double(i); });
      team.sync();
      const cosim::Sums<2> s = team.sum<2>(n, [&](std::size_t i) {
        return cosim::Sums<2>{{v[i], v[i] * v[i]}};
      });
      o[2 * team.rank()] = s[0];
      o[2 * team.rank() + 1] = s[1];
    });
    const std::vector<double> host = out.to_host();
    const double m = double(n - 1);
    const double first = m * (m + 1) / 2, second = m * (m + 1) * (2 * m + 1) / 6;
    const std::size_t threads = b.is_cuda() ? cosim::team_max_threads : 1;
    for (std::size_t t = 0; t < threads; ++t) {
      ASSERT_EQ(host[2 * t], first) << "n = " << n << ", thread " << t;
      ASSERT_EQ(host[2 * t + 1], second) << "n = " << n << ", thread " << t;
    }
  }
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(TeamPcg);
