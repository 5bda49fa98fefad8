// The dense solver (fem.solver = "dense": the inverse of the contact-free system and a per-window
// Woodbury correction for the contact rows) against Eigen's sparse Cholesky ("direct") on the
// paper's tool mesh over windows of different contact data, on each backend; Dirichlet nodes on
// the contact boundary; the energy balance of an insulated tool; the memory limit refusal.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/fem/dense_solver.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "fem_cases.hpp"

using namespace cosim::fem;
using namespace cosim::fem::testing;
using cosim::coupling::WorkpieceToTool;

namespace {

// Prescribed contact (hc [W/(m2 K)], T_wp [K], q_fri [W/m2]) on the named groups.
WorkpieceToTool contact(const Case& c, const std::vector<std::string>& groups, double hc,
                        double workpiece_temperature, double friction_flux) {
  WorkpieceToTool data = empty_interface_data(c.interface);
  for (const std::string& group : groups)
    add_prescribed_contact(c.mesh, c.interface, c.mesh.require_group(group), hc,
                           workpiece_temperature, friction_flux, data);
  return data;
}

// Four windows, each with different contact: rake and edge at 1e6; none; edge and flank at 1e8
// (conductance far above the conduction scale k / h); every face at 1e7 with every third segment
// out of thermal contact (its contact-matrix entries and weighted temperatures zero, friction heat
// still coming in there), as in a cut.
std::vector<WorkpieceToTool> changing_contact(const Case& c) {
  std::vector<WorkpieceToTool> windows;
  windows.push_back(contact(c, {"rake", "edge"}, 1e6, 900, 2e7));
  windows.push_back(empty_interface_data(c.interface));
  windows.push_back(contact(c, {"edge", "flank"}, 1e8, 1100, 5e7));
  WorkpieceToTool partial = contact(c, {"rake", "edge", "flank"}, 1e7, 800, 1e7);
  for (std::size_t s = 0; s < partial.contact_matrix_aa.size(); s += 3) {
    partial.contact_matrix_aa[s] = partial.contact_matrix_ab[s] = partial.contact_matrix_bb[s] = 0;
    partial.weighted_temperature_a[s] = partial.weighted_temperature_b[s] = 0;
  }
  windows.push_back(partial);
  return windows;
}

struct Window {
  std::vector<double> temperature;  // [K] at the window's end
  double heat_in;                   // [J/m] booked in the window
  double energy;                    // [J/m] at the window's end
};

// Runs the windows, `steps` steps each (one advance of steps - 1, then one of 1: a captured
// step replayed, then once more).
std::vector<Window> run_windows(const cosim::Backend& backend, const Case& c,
                                const TimeOptions& options,
                                const std::vector<WorkpieceToTool>& windows, std::size_t steps) {
  ThermalSolver solver(backend, c.mesh, c.system, c.interface, options, 300);
  std::vector<Window> out;
  for (const WorkpieceToTool& data : windows) {
    solver.set_interface_data(data);
    solver.advance(steps - 1);
    solver.advance(1);
    out.push_back({solver.temperature(), solver.take_heat_in(), solver.internal_energy()});
  }
  EXPECT_EQ(solver.steps_done(), windows.size() * steps);
  EXPECT_EQ(solver.linear_iterations(), 0u);
  return out;
}

// Dense against direct, window by window: temperatures to `temperature_tolerance` of max |T|,
// heat books and energy to 1e-10 relative. Returns the largest temperature difference.
double compare(const std::vector<Window>& dense, const std::vector<Window>& direct,
               double temperature_tolerance) {
  double worst = 0;
  for (std::size_t w = 0; w < direct.size(); ++w) {
    const double difference = max_relative_difference(dense[w].temperature, direct[w].temperature);
    worst = std::max(worst, difference);
    EXPECT_LT(difference, temperature_tolerance) << "window " << w;
    EXPECT_NEAR(dense[w].heat_in, direct[w].heat_in, 1e-10 * std::abs(direct[w].heat_in))
        << "window " << w;
    EXPECT_NEAR(dense[w].energy, direct[w].energy, 1e-10 * std::abs(direct[w].energy))
        << "window " << w;
  }
  return worst;
}

// The same windows by the sparse Cholesky on the CPU and by the dense solver on `backend`
// (options: scheme, mass, dt; its solver is set here), compared; the direct run's windows.
std::vector<Window> dense_against_direct(const cosim::Backend& backend, const Case& c,
                                         TimeOptions options,
                                         const std::vector<WorkpieceToTool>& windows,
                                         std::size_t steps, const char* what) {
  options.solver = LinearSolverKind::direct;
  const std::vector<Window> expected =
      run_windows(cosim::Backend::cpu(), c, options, windows, steps);
  options.solver = LinearSolverKind::dense;
  // On CUDA with the step captured into a graph (one graph for every window) and without.
  for (bool graphs : backend.is_cuda() ? std::vector<bool>{true, false} : std::vector<bool>{true}) {
    options.cuda_graphs = graphs;
    const std::vector<Window> got = run_windows(backend, c, options, windows, steps);
    const double worst = compare(got, expected, 1e-12);
    std::printf("%s%s, %s (%zu nodes, %zu windows): max |T - T_direct| / max T = %.2e\n",
                backend.description().c_str(), graphs ? "" : " without graphs", what,
                c.mesh.node_count(), windows.size(), worst);
  }
  return expected;
}

double peak(const std::vector<double>& T) { return *std::max_element(T.begin(), T.end()); }

}  // namespace

class DenseSolverTest : public cosim::testing::OnEachBackend {};

// Crank-Nicolson (consistent mass) at 100x the explicit bound on the paper's tool mesh, four
// windows of different contact (new rows P each window, and none): the dense solver on the
// backend against the sparse Cholesky on the CPU.
TEST_P(DenseSolverTest, MatchesTheDirectSolveOverWindowsOfChangingContact) {
  COSIM_SKIP_WITHOUT_GPU();
  std::optional<TriangleMesh> mesh = paper_tool_mesh();
  if (!mesh) GTEST_SKIP() << "no gmsh and no cached tool mesh (COSIM_MESH_CACHE)";
  const Case c = make_case(std::move(*mesh), tungsten_carbide, {"top", "back"}, 300,
                           {"rake", "edge", "flank"});
  const std::vector<WorkpieceToTool> windows = changing_contact(c);
  const TimeOptions options{TimeScheme::crank_nicolson, MassMatrix::consistent,
                            LinearSolverKind::dense, 100 * explicit_bound(c, windows[0])};
  const std::vector<Window> expected =
      dense_against_direct(backend(), c, options, windows, 4, "paper tool, changing contact");
  EXPECT_GT(peak(expected.back().temperature), 305) << "the contact should have heated the tool";
}

// Contact on Dirichlet nodes: the bottom face is held at 300 K and in contact (hc 1e8: its rows
// are not part of the correction at all), then the right face, which shares the Dirichlet
// corner, joins it. Backward Euler, lumped mass.
TEST_P(DenseSolverTest, DirichletNodesOnTheContactBoundary) {
  COSIM_SKIP_WITHOUT_GPU();
  const Case c = make_case(structured_rectangle(1e-3, 0.8e-3, 30, 24), tungsten_carbide, {"bottom"},
                           300, {"bottom", "right"});
  const std::vector<WorkpieceToTool> windows = {contact(c, {"bottom"}, 1e8, 900, 2e7),
                                                contact(c, {"bottom", "right"}, 1e8, 900, 2e7)};
  const TimeOptions options{TimeScheme::backward_euler, MassMatrix::lumped, LinearSolverKind::dense,
                            100 * explicit_bound(c, windows[1])};
  const std::vector<Window> expected =
      dense_against_direct(backend(), c, options, windows, 3, "contact on Dirichlet nodes");
  for (double t : expected[0].temperature)
    ASSERT_NEAR(t, 300.0, 1e-9) << "contact on Dirichlet nodes alone changes nothing";
  EXPECT_GT(peak(expected[1].temperature), 305) << "the right face should have heated the plate";
}

// An insulated tool (no Dirichlet face) by the dense solver: the heat stored (from the triangle
// areas) equals the heat through the contact computed here from each window's message and the
// temperatures of every step, to 1e-10, over the changing windows; and the Cholesky solve.
TEST_P(DenseSolverTest, InsulatedToolStoresTheContactHeat) {
  COSIM_SKIP_WITHOUT_GPU();
  std::optional<TriangleMesh> mesh = paper_tool_mesh();
  if (!mesh) GTEST_SKIP() << "no gmsh and no cached tool mesh (COSIM_MESH_CACHE)";
  const Case c = make_case(std::move(*mesh), tungsten_carbide, {}, 300, {"rake", "edge", "flank"});
  const std::vector<WorkpieceToTool> windows = changing_contact(c);
  TimeOptions options{TimeScheme::crank_nicolson, MassMatrix::consistent, LinearSolverKind::dense,
                      100 * explicit_bound(c, windows[0])};
  // Against the Cholesky solve too: here the last window's rows P are 119 (every free boundary
  // node), so Gauss-Jordan runs in global memory on the H100 (118 still fit shared memory).
  dense_against_direct(backend(), c, options, windows, 3, "insulated tool");
  ThermalSolver solver(backend(), c.mesh, c.system, c.interface, options, 300);
  const double theta = theta_of(options.scheme), dt = options.time_step;
  double heat_in = 0, booked = 0;
  std::vector<double> before = solver.temperature();
  for (const WorkpieceToTool& data : windows) {
    solver.set_interface_data(data);
    for (int step = 0; step < 3; ++step) {
      solver.advance(1);
      const std::vector<double> after = solver.temperature();
      heat_in += dt * ((1 - theta) * contact_heat_rate(c, data, before) +
                       theta * contact_heat_rate(c, data, after));
      before = after;
    }
    booked += solver.take_heat_in();
  }
  const double stored = stored_heat(c, tungsten_carbide, before, 300);
  EXPECT_GT(stored, 0);
  EXPECT_NEAR(stored, heat_in, 1e-10 * std::abs(heat_in)) << "stored " << stored << " J/m";
  EXPECT_NEAR(booked, heat_in, 1e-12 * std::abs(heat_in));
  std::printf("%s: insulated tool, (stored - contact heat) / contact heat = %.2e\n",
              backend().description().c_str(), (stored - heat_in) / heat_in);
}

// The operator above the memory limit: an InputError naming the limit and the memory it needs,
// before any setup (DenseSolver::memory_bytes, k_max the free boundary nodes).
TEST_P(DenseSolverTest, RefusesAboveTheMemoryLimit) {
  COSIM_SKIP_WITHOUT_GPU();
  const Case c = make_case(structured_rectangle(1e-3, 0.8e-3, 20, 16), tungsten_carbide, {"top"},
                           300, {"bottom", "left"});
  std::size_t free_boundary = 0;
  for (std::uint32_t node : c.interface.boundary_node)
    free_boundary += c.system.dirichlet[node] ? 0 : 1;
  // With tiles of 32 (asked for: the count below is for that edge): the upper-triangular 32 x 32
  // tiles of the inverse, W and Z^T (k_max x n each), the partial sums (blocks x blocks x 32) and
  // w (k_max).
  const std::size_t n = c.mesh.node_count(), blocks = (n + 31) / 32,
                    bytes = (blocks * (blocks + 1) / 2 * 32 * 32 + 2 * free_boundary * n +
                             blocks * blocks * 32 + free_boundary) *
                            8;
  EXPECT_EQ(DenseSolver::memory_bytes(n, free_boundary, 32), bytes);
  TimeOptions options{TimeScheme::backward_euler, MassMatrix::lumped, LinearSolverKind::dense,
                      1e-3};
  options.dense_tile = 32;
  options.dense_memory_limit = bytes - 1;
  try {
    ThermalSolver solver(backend(), c.mesh, c.system, c.interface, options, 300);
    ADD_FAILURE() << "a limit one byte below the operator should be refused";
  } catch (const cosim::InputError& error) {
    const std::string message = error.what();
    const std::string needed = "needs " + cosim::with_unit(double(bytes), "B") + " for";
    EXPECT_NE(message.find("dense_memory_limit"), std::string::npos) << message;
    EXPECT_NE(message.find(needed), std::string::npos) << message << " (wanted " << needed << ")";
  }
  options.dense_memory_limit = bytes;
  EXPECT_NO_THROW(ThermalSolver(backend(), c.mesh, c.system, c.interface, options, 300));
}

namespace {

// DenseSolver alone on a small matrix: S0 (dense, SPD, stored as CSR), rows P, a symmetric U; x
// against Eigen's full-pivot LU of S0 + P U P^T. Returns max |x - x_ref|.
double woodbury_error(const cosim::Backend& backend, const Eigen::MatrixXd& S0,
                      const std::vector<std::uint32_t>& rows, const Eigen::MatrixXd& U) {
  const auto n = std::size_t(S0.rows());
  std::vector<std::int32_t> row_start = {0}, column;
  std::vector<double> values;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j)
      if (S0(Eigen::Index(i), Eigen::Index(j)) != 0) {
        column.push_back(std::int32_t(j));
        values.push_back(S0(Eigen::Index(i), Eigen::Index(j)));
      }
    row_start.push_back(std::int32_t(column.size()));
  }
  DenseSolver dense(backend, row_start, column, values, rows.size(), 1 << 20);
  std::vector<double> low_rank(rows.size() * rows.size());
  Eigen::MatrixXd S = S0;
  for (std::size_t a = 0; a < rows.size(); ++a)
    for (std::size_t b = 0; b < rows.size(); ++b) {
      low_rank[a * rows.size() + b] = U(Eigen::Index(a), Eigen::Index(b));
      S(rows[a], rows[b]) += U(Eigen::Index(a), Eigen::Index(b));
    }
  cosim::DeviceArray<double> device_low_rank(backend, std::span<const double>(low_rank));
  dense.begin_update(rows);
  dense.finish_update(device_low_rank.data());
  Eigen::VectorXd b = Eigen::VectorXd::Zero(S0.rows());
  for (std::size_t i = 0; i < n; ++i) b[Eigen::Index(i)] = 1.0 + 0.25 * double(i * i % 7);
  const Eigen::VectorXd expected = S.fullPivLu().solve(b);
  cosim::DeviceArray<double> device_b(backend, std::span<const double>(b.data(), n)),
      device_x(backend, n);
  dense.solve(device_b.data(), device_x.data());
  const std::vector<double> x = device_x.to_host();
  double error = 0;
  for (std::size_t i = 0; i < n; ++i)
    error = std::max(error, std::abs(x[i] - expected[Eigen::Index(i)]));
  return error;
}

}  // namespace

// The Woodbury correction and its Gauss-Jordan with partial pivoting on matrices small enough to
// check by hand: a general SPD S0 with an indefinite U; S0 = I with U making the leading pivot of
// I + U C zero (a row swap is needed); and I + U C singular, a NumericalError.
TEST_P(DenseSolverTest, WoodburyCorrectionWithPivotingOnSmallMatrices) {
  COSIM_SKIP_WITHOUT_GPU();
  Eigen::MatrixXd S0 = 4 * Eigen::MatrixXd::Identity(6, 6);
  for (int i = 0; i + 1 < 6; ++i) S0(i, i + 1) = S0(i + 1, i) = -1;
  Eigen::MatrixXd U(3, 3);
  U << 0.3, -0.2, 0.0, -0.2, -0.5, 0.7, 0.0, 0.7, 2.0;
  EXPECT_LT(woodbury_error(backend(), S0, {1, 2, 4}, U), 1e-14);

  Eigen::MatrixXd swap(2, 2);
  swap << -1, 2, 2, 1;  // I + U = [[0, 2], [2, 2]]: the first pivot is zero
  EXPECT_LT(woodbury_error(backend(), Eigen::MatrixXd::Identity(4, 4), {1, 3}, swap), 1e-14);

  try {
    woodbury_error(backend(), Eigen::MatrixXd::Identity(3, 3), {0, 2},
                   -Eigen::MatrixXd::Identity(2, 2));
    ADD_FAILURE() << "I + U C = 0 should be refused";
  } catch (const cosim::NumericalError& error) {
    EXPECT_NE(std::string(error.what()).find("singular"), std::string::npos) << error.what();
  }
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(DenseSolverTest);
