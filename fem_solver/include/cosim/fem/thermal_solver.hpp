// The tool's transient heat conduction on a backend: M dT/dt + (K + H) T = F + G, by forward
// Euler with lumped M (stability bound checked) or the theta scheme (backward Euler,
// Crank-Nicolson) solved by PCG (CPU or CUDA, one source), Eigen's sparse Cholesky (CPU), or the
// dense inverse with a per-window contact correction (dense_solver.hpp; small meshes).
// The contact terms H, F, G come each window as a coupling::WorkpieceToTool.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/fem/assembly.hpp"
#include "cosim/fem/mesh.hpp"

namespace cosim::fem {

enum class TimeScheme { forward_euler, backward_euler, crank_nicolson };
enum class MassMatrix { lumped, consistent };
enum class LinearSolverKind { cg, direct, dense };

struct TimeOptions {
  TimeScheme scheme = TimeScheme::forward_euler;
  MassMatrix mass = MassMatrix::lumped;  // forward Euler always uses the lumped mass
  LinearSolverKind solver = LinearSolverKind::cg;
  double time_step = 1e-3;  // [s]
  // The members that are scene keys ([fem]) default to the keys' defaults.
  double cg_tolerance = *keys::fem::cg_tolerance.fallback;  // [1] relative residual
  int cg_max_iterations = int(*keys::fem::cg_max_iterations.fallback);
  int cg_check_every = 8;  // iterations between host checks of the residual (multi-kernel CG)
  bool cuda_graphs = *keys::fem::cuda_graphs.fallback;  // capture repeated work into CUDA graphs
  // Systems of up to this many rows run every implicit step of an advance() in one team
  // launch (team_pcg.hpp: one CUDA block, the CG loop inside); larger ones take the
  // multi-kernel PCG (pcg.hpp). automatic_team_rows: every size on the CPU (the team CG was
  // 3x faster there at 2.7k to 245k rows), up to gpu_team_max_rows on CUDA (H100: the block
  // won 3.3x at 2,716 rows and lost 4.4x at 24,988; docs/benchmarks.md).
  std::size_t cg_team_max_rows = automatic_team_rows;
  // Team CG work vectors (five, and the solution) kept in the block's shared memory where they
  // fit (0 ... 6; the rest in global memory). Ignored on the CPU.
  int cg_team_shared_vectors = 6;
  // Threads of the team on the GPU (a multiple of 32 up to 1,024; 0: the rows rounded up to a
  // warp, at most 1,024). Ignored on the CPU.
  unsigned cg_team_threads = 0;
  // Team CG initial guesses: projection onto up to this many earlier solutions of the window
  // (solution_projection.hpp; at most 8), or 0 for the extrapolation 2 T^n - T^(n-1).
  int cg_projection_vectors = 8;
  // Dense solver: refused when its arrays (DenseSolver::memory_bytes: about n^2 / 2 + 2 n k_max
  // doubles, k_max the free boundary nodes) would exceed this many bytes; the edge of the tiles
  // of its inverse, 16, 32 or 64 (0: the default, 64: the fastest on the H100, docs/benchmarks.md).
  std::size_t dense_memory_limit = std::size_t(*keys::fem::dense_memory_limit.fallback);
  unsigned dense_tile = 0;
  // Dense solver on CUDA: keep its inverse in persisting L2 (DenseSolver::persist_in_l2).
  bool dense_l2_persisting = false;
  static constexpr std::size_t automatic_team_rows = ~std::size_t(0);
  static constexpr std::size_t gpu_team_max_rows = 6000;  // interpolated between the two
};

double theta_of(TimeScheme scheme);
const char* to_string(TimeScheme scheme);
const char* to_string(LinearSolverKind solver);  // "cg", "direct", "dense"

class ThermalSolver {
 public:
  ThermalSolver(const Backend& backend, const TriangleMesh& mesh, const AssembledSystem& system,
                const ToolInterface& interface, const TimeOptions& options,
                double initial_temperature);
  ~ThermalSolver();
  ThermalSolver(const ThermalSolver&) = delete;
  ThermalSolver& operator=(const ThermalSolver&) = delete;

  // Takes the interface data of a window: updates the contact rows of H and the loads F + G on
  // the backend (and refactors for the direct solver). For forward Euler, a time step above the
  // stability bound with these terms is refused (InputError giving the bound).
  void set_interface_data(const coupling::WorkpieceToTool& data);

  // Advances `steps` time steps of options().time_step.
  void advance(std::size_t steps);

  // The forward-Euler stability bound [s] for the current H: 2 / max_i sum_j |A_ij| / m_i over
  // the free rows (Gershgorin: every eigenvalue of M_L^-1 A lies below that maximum).
  double explicit_stability_bound() const;
  // Forward Euler: the sub-steps each step of the current window takes (1 unless this window's
  // contact terms put the bound below the time step; at most 1000, else NumericalError).
  std::size_t explicit_substeps() const noexcept { return explicit_substeps_; }

  // Replaces the nodal temperatures (n values [K]; Dirichlet nodes keep their prescribed value).
  void set_temperature(const std::vector<double>& temperature);
  std::vector<double> temperature() const;           // [K] per node
  std::vector<double> boundary_temperature() const;  // [K] per interface node
  double internal_energy() const;  // [J/m] int rho cp T dA (lumped: sum m_i T_i), T_ref = 0 K
  // [J/m] heat that entered through the contact terms since the last call (then restarts at 0).
  double take_heat_in();
  double time() const noexcept { return time_; }
  std::uint64_t steps_done() const noexcept { return steps_; }
  // Total PCG iterations so far (0 for explicit or direct).
  std::uint64_t linear_iterations() const noexcept { return linear_iterations_; }
  // [s] the once-per-run host setup of the linear solver (dense: the inverse), 0 for the others.
  double linear_setup_seconds() const noexcept;
  const TimeOptions& options() const noexcept { return options_; }
  const Backend& backend() const noexcept;

 private:
  void advance_explicit(std::size_t steps, double dt);  // forward-Euler steps of dt
  void advance_on_team(std::size_t steps);              // the implicit steps by the team CG
  void advance_dense(std::size_t steps);                // the implicit steps by the dense solver
  void update_dense(const std::vector<double>& terms);  // its contact correction per window
  struct State;
  std::unique_ptr<State> state_;
  TimeOptions options_;
  double time_ = 0;
  std::uint64_t steps_ = 0;
  std::uint64_t linear_iterations_ = 0;
  // Forward Euler: sub-steps per step, more than one where a window's contact terms put the
  // stability bound below the time step (set_interface_data).
  std::size_t explicit_substeps_ = 1;
  static constexpr std::size_t max_explicit_substeps = 1000;
};

}  // namespace cosim::fem
