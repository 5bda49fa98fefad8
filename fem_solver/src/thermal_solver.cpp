// Time integration of the tool's heat equation on a backend (one source for CPU and CUDA).
#include "cosim/fem/thermal_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>

#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/team.hpp"
#include "cosim/core/units.hpp"
#include "cosim/fem/dense_solver.hpp"
#include "cosim/fem/direct_solver.hpp"
#include "cosim/fem/pcg.hpp"
#include "cosim/fem/solution_projection.hpp"
#include "cosim/fem/team_pcg.hpp"

#if defined(__CUDACC__)
#include <cuda_runtime.h>

#include "cosim/core/cuda_check.hpp"
#endif

namespace cosim::fem {

// The kernels as free functions over raw pointers (nvcc's extended lambdas may not be defined
// in members of a private nested class).
namespace thermal_detail {

using coupling::segment_heat_rate;  // the heat rate through one segment's terms

struct Segments {
  std::size_t count;
  const double* terms;
  const std::uint32_t *a, *b;
  double* heat;  // accumulated heat per segment [J/m]
};

// Heat into the tool through the contact terms at temperature T, times weight, added per segment.
void accumulate_heat(const Backend& backend, Segments g, const double* T, double weight) {
  forall(backend, g.count, [=] COSIM_LAMBDA(std::size_t s) {
    g.heat[s] += weight * segment_heat_rate(g.terms + segment_term_count * s, T[g.a[s]], T[g.b[s]]);
  });
}

struct ExplicitOperator {
  std::size_t n;
  const std::int32_t *row_start, *column;
  const double *values, *lumped_mass, *load, *dirichlet_temperature;
  const std::uint8_t* dirichlet;
};

// One forward-Euler step from `from` to `to` (lumped mass) and its heat books, in one launch:
// index i updates node i and books segment i (both only read `from`).
void explicit_step(const Backend& backend, ExplicitOperator op, Segments g, const double* from,
                   double* to, double dt) {
  const std::size_t count = op.n > g.count ? op.n : g.count;
  forall(backend, count, [=] COSIM_LAMBDA(std::size_t i) {
    if (i < g.count)
      g.heat[i] +=
          dt * segment_heat_rate(g.terms + segment_term_count * i, from[g.a[i]], from[g.b[i]]);
    if (i >= op.n) return;
    if (op.dirichlet[i]) {
      to[i] = op.dirichlet_temperature[i];
      return;
    }
    double flux = op.load[i];
    for (std::int32_t k = op.row_start[i]; k < op.row_start[i + 1]; ++k)
      flux -= op.values[k] * from[op.column[k]];
    to[i] = from[i] + dt * flux / op.lumped_mass[i];
  });
}

// The right-hand side of the theta step, (M/dt - (1 - theta) A) T + F - lifting, with the
// prescribed value at Dirichlet rows.
struct ThetaRhs {
  const std::int32_t *row_start, *column;
  const double *matrix, *load, *lift, *dirichlet_temperature;
  const std::uint8_t* dirichlet;
};

COSIM_HD inline double theta_rhs_row(const ThetaRhs& q, std::size_t i, const double* T) {
  if (q.dirichlet[i]) return q.dirichlet_temperature[i];
  double value = q.load[i] - q.lift[i];
  for (std::int32_t k = q.row_start[i]; k < q.row_start[i + 1]; ++k)
    value += q.matrix[k] * T[q.column[k]];
  return value;
}

// Every implicit step of an advance() on one team (team_pcg.hpp): heat books, right-hand side,
// initial guess 2 T^n - T^(n-1), the CG solve, the update; stops at the first solve that fails.
struct ImplicitTeam {
  CsrView system;
  ThetaRhs rhs_operator;
  const double* inverse_diagonal;
  double *temperature, *previous, *rhs;
  // Initial guesses: projection onto earlier solutions (basis.capacity > 0; guess: n values,
  // projection_count: the basis size, kept across launches) or 2 T^n - T^(n-1).
  ProjectionBasis basis;
  double *guess, *projection_count;
  double* work;        // team_step_vector_count * n values in global memory
  int shared_vectors;  // how many of the work vectors live in shared memory instead
  Segments segments;
  double dt, theta, tolerance;
  int max_iterations;
  std::size_t steps;
  // [0] CG iterations in all, [1] steps done, [2] 1 if a solve failed, [3] its relative
  // residual, [4] its iterations.
  double* status;
};
inline constexpr std::size_t implicit_status_count = 5;
// The team CG's vectors and the solution, in this order of priority for shared memory.
inline constexpr int team_step_vector_count = team_pcg_vector_count + 1;

void implicit_steps_on_team(const Backend& backend, ImplicitTeam t, unsigned threads,
                            std::size_t shared_bytes) {
  run_team(backend, threads, shared_bytes, [=] COSIM_LAMBDA(Team & team) {
    const std::size_t n = t.system.n;
    double* vector[team_step_vector_count];
    double* shared = static_cast<double*>(team.shared_memory());
    for (int k = 0; k < team_step_vector_count; ++k)
      vector[k] = k < t.shared_vectors ? shared + std::size_t(k) * n : t.work + std::size_t(k) * n;
    const TeamPcgVectors v{vector[0], vector[1], vector[2], vector[3], vector[4]};
    const Segments g = t.segments;
    double *T = t.temperature, *previous = t.previous, *rhs = t.rhs;
    double* next = vector[team_pcg_vector_count];  // the solution, T^(n+1)
    const bool project = t.basis.capacity > 0;
    double* guess = t.guess;
    int count = int(t.projection_count[0]);
    double iterations = 0;
    std::size_t step = 0;
    TeamPcgResult result;
    for (; step < t.steps; ++step) {
      const double before = (1 - t.theta) * t.dt, after = t.theta * t.dt;
      team.for_each(g.count, [&](std::size_t k) {
        g.heat[k] +=
            before * segment_heat_rate(g.terms + segment_term_count * k, T[g.a[k]], T[g.b[k]]);
      });
      team.for_each(n, [&](std::size_t i) {
        next[i] = 2 * T[i] - previous[i];
        rhs[i] = theta_rhs_row(t.rhs_operator, i, T);
        if (project && count == 0) v.p[i] = T[i];
      });
      team.sync();
      if (project) {
        if (count == 0) count = projection_add(team, t.system, t.basis, 0, v.p, v.w);
        projection_guess(team, t.basis, count, rhs, guess);
        team.for_each(n, [&](std::size_t i) { next[i] = guess[i]; });
        team.sync();
      }
      result =
          team_pcg(team, t.system, t.inverse_diagonal, rhs, next, v, t.tolerance, t.max_iterations);
      iterations += result.iterations;
      if (!result.converged) break;
      if (project) {
        // The new direction, the solution less its projection; a full basis restarts from the
        // latest solution at the next step.
        team.for_each(n, [&](std::size_t i) { v.p[i] = next[i] - guess[i]; });
        team.sync();
        count =
            count < t.basis.capacity ? projection_add(team, t.system, t.basis, count, v.p, v.w) : 0;
      }
      team.for_each(n, [&](std::size_t i) {
        previous[i] = T[i];
        T[i] = next[i];
      });
      team.sync();
      team.for_each(g.count, [&](std::size_t k) {
        g.heat[k] +=
            after * segment_heat_rate(g.terms + segment_term_count * k, T[g.a[k]], T[g.b[k]]);
      });
    }
    if (team.leader()) {
      if (project) t.projection_count[0] = count;
      t.status[0] = iterations;
      t.status[1] = double(step);
      t.status[2] = result.converged || t.steps == 0 ? 0 : 1;
      t.status[3] = result.relative_residual;
      t.status[4] = result.iterations;
    }
  });
}

// The dense solver's low-rank part U = theta H[P, P] (k x k): the local index of each node in
// the rows P (-1 elsewhere), U zeroed, then contact entry c at (row[c], column[c]) lands at
// (local[row], local[column]) when both are rows of P.
struct ContactEntries {
  std::size_t count;
  const std::int32_t *row, *column, *term_start, *term_index;
};

void build_contact_update(const Backend& backend, ContactEntries e, const double* terms,
                          std::size_t n, const std::uint32_t* rows, std::size_t k,
                          std::int32_t* local, double theta, double* U) {
  forall(backend, n > k * k ? n : k * k, [=] COSIM_LAMBDA(std::size_t i) {
    if (i < n) local[i] = -1;
    if (i < k * k) U[i] = 0;
  });
  forall(backend, k, [=] COSIM_LAMBDA(std::size_t a) { local[rows[a]] = std::int32_t(a); });
  forall(backend, e.count, [=] COSIM_LAMBDA(std::size_t c) {
    const std::int32_t a = local[e.row[c]], b = local[e.column[c]];
    if (a < 0 || b < 0) return;
    double h = 0;
    for (std::int32_t t = e.term_start[c]; t < e.term_start[c + 1]; ++t)
      h += terms[e.term_index[t]];
    U[std::size_t(a) * k + std::size_t(b)] = theta * h;
  });
}

// One theta step by the dense solver, 3 launches: the heat books at the step's start temperature
// and the right-hand side (one launch: both only read T), then the solve straight into T (2).
// books_weight [s]: the step's (1 - theta) dt, plus the theta dt of the previous step's books
// after (same T) when the caller left them to this launch; this step's books after are the
// caller's (the next step, or one launch at the end of the advance).
void dense_step(const Backend& backend, const ThetaRhs& q, Segments g, std::size_t n, double* T,
                double* rhs, const DenseSolver& dense, double books_weight) {
  forall(backend, n > g.count ? n : g.count, [=] COSIM_LAMBDA(std::size_t i) {
    if (i < g.count)
      g.heat[i] +=
          books_weight * segment_heat_rate(g.terms + segment_term_count * i, T[g.a[i]], T[g.b[i]]);
    if (i < n) rhs[i] = theta_rhs_row(q, i, T);
  });
  dense.solve(rhs, T);
}

}  // namespace thermal_detail

namespace {
template <class T>
DeviceArray<T> upload(const Backend& backend, const std::vector<T>& host) {
  return DeviceArray<T>(backend, std::span<const T>(host.data(), host.size()));
}
}  // namespace

struct ThermalSolver::State {
  Backend backend;
  std::size_t n = 0, nnz = 0, segments = 0, interface_nodes = 0, contact_entries = 0;
  std::vector<std::int32_t> host_row_start, host_column;
  std::vector<double> host_lumped_mass;
  std::vector<std::uint8_t> host_dirichlet;
  DeviceArray<std::int32_t> row_start, column;
  DeviceArray<double> operator_fixed, operator_values, consistent_mass, lumped_mass;
  DeviceArray<double> load_fixed, load;
  DeviceArray<std::uint8_t> dirichlet;
  DeviceArray<double> dirichlet_temperature;
  DeviceArray<std::int32_t> contact_position, term_start, term_index, load_start, load_index;
  DeviceArray<std::uint32_t> boundary_node, segment_a, segment_b;
  DeviceArray<double> segment_terms, segment_heat;
  DeviceArray<double> temperature, next_temperature, scratch;
  // Implicit: system S = M/dt + theta A (Dirichlet rows and columns eliminated), right-hand
  // side matrix B = M/dt - (1 - theta) A, lifting of the eliminated columns, Jacobi diagonal.
  DeviceArray<double> system_values, rhs_values, lift, inverse_diagonal, rhs;
  // Implicit: the temperature of the step before, for the initial guess 2 T^n - T^(n-1) of
  // the solve (which is done in next_temperature, so the CG graph's pointers never change).
  DeviceArray<double> previous_temperature;
  std::unique_ptr<PcgSolver> pcg;
  std::unique_ptr<DirectSolver> direct;
  // The dense solver: the contact entries' rows and columns (host and device), the host copy of
  // the gather map, the local index of each node in this window's rows P, U = theta H[P, P].
  std::unique_ptr<DenseSolver> dense;
  std::vector<std::int32_t> host_contact_row, host_contact_column, host_term_start, host_term_index;
  DeviceArray<std::int32_t> contact_row, contact_column, dense_local;
  DeviceArray<double> dense_update;
  // The team path (implicit CG with n <= cg_team_max_rows): work vectors, status, launch shape.
  bool team = false;
  DeviceArray<double> team_work, team_status;
  // Projection of the initial guesses: basis (x_k, then A x_k), the guess, the basis size.
  DeviceArray<double> projection_basis, projection_guess, projection_count;
  int projection_vectors = 0;
  unsigned team_threads = 0;
  int team_shared_vectors = 0;
#if defined(__CUDACC__)
  cudaGraphExec_t explicit_pair = nullptr;
  // One implicit step by the dense solver: the first of an advance (books (1 - theta) dt before)
  // and the others (books dt: the previous step's after and this one's before).
  cudaGraphExec_t dense_step[2] = {nullptr, nullptr};
  ~State() {
    if (explicit_pair) cudaGraphExecDestroy(explicit_pair);
    for (cudaGraphExec_t graph : dense_step)
      if (graph) cudaGraphExecDestroy(graph);
  }
#endif

  thermal_detail::ThetaRhs rhs_operator() {
    return {row_start.data(), column.data(), rhs_values.data(),
            load.data(),      lift.data(),   dirichlet_temperature.data(),
            dirichlet.data()};
  }
  thermal_detail::Segments segment_view() {
    return {segments, segment_terms.data(), segment_a.data(), segment_b.data(),
            segment_heat.data()};
  }
  void accumulate_heat(const double* T, double weight) {
    thermal_detail::accumulate_heat(backend, segment_view(), T, weight);
  }
  void explicit_step(const double* from, double* to, double dt) {
    const thermal_detail::ExplicitOperator op{n,
                                              row_start.data(),
                                              column.data(),
                                              operator_values.data(),
                                              lumped_mass.data(),
                                              load.data(),
                                              dirichlet_temperature.data(),
                                              dirichlet.data()};
    thermal_detail::explicit_step(backend, op, segment_view(), from, to, dt);
  }
};

ThermalSolver::ThermalSolver(const Backend& backend, const TriangleMesh& mesh,
                             const AssembledSystem& system, const ToolInterface& interface,
                             const TimeOptions& options, double initial_temperature)
    : state_(std::make_unique<State>()), options_(options) {
  State& s = *state_;
  s.backend = backend;
  s.n = mesh.node_count();
  s.nnz = system.pattern.nonzeros();
  s.segments = interface.segment_count();
  s.interface_nodes = interface.boundary_node.size();
  s.contact_entries = interface.contact_position.size();
  s.host_row_start = system.pattern.row_start;
  s.host_column = system.pattern.column;
  s.host_lumped_mass = system.lumped_mass;
  s.host_dirichlet = system.dirichlet;
  s.row_start = upload(backend, system.pattern.row_start);
  s.column = upload(backend, system.pattern.column);
  std::vector<double> fixed(s.nnz);
  for (std::size_t k = 0; k < s.nnz; ++k) fixed[k] = system.stiffness[k] + system.convection[k];
  s.operator_fixed = upload(backend, fixed);
  s.operator_values = upload(backend, fixed);
  s.consistent_mass = upload(backend, system.consistent_mass);
  s.lumped_mass = upload(backend, system.lumped_mass);
  s.load_fixed = upload(backend, system.convection_load);
  s.load = upload(backend, system.convection_load);
  s.dirichlet = upload(backend, system.dirichlet);
  s.dirichlet_temperature = upload(backend, system.dirichlet_temperature);
  s.contact_position = upload(backend, interface.contact_position);
  s.term_start = upload(backend, interface.term_start);
  s.term_index = upload(backend, interface.term_index);
  s.load_start = upload(backend, interface.load_start);
  s.load_index = upload(backend, interface.load_index);
  s.boundary_node = upload(backend, interface.boundary_node);
  s.segment_a = upload(backend, interface.segment_a);
  s.segment_b = upload(backend, interface.segment_b);
  s.segment_terms = DeviceArray<double>(backend, s.segments * segment_term_count);
  s.segment_terms.set_zero();
  s.segment_heat = DeviceArray<double>(backend, s.segments);
  s.segment_heat.set_zero();
  std::vector<double> initial(s.n, initial_temperature);
  for (std::size_t i = 0; i < s.n; ++i)
    if (system.dirichlet[i]) initial[i] = system.dirichlet_temperature[i];
  s.temperature = upload(backend, initial);
  s.next_temperature = upload(backend, initial);
  s.scratch = DeviceArray<double>(backend, s.n);
  if (options.scheme != TimeScheme::forward_euler) {
    if (options.solver == LinearSolverKind::direct && backend.is_cuda())
      throw InputError(
          "the direct solver (Eigen sparse Cholesky) runs on the CPU only; use "
          "solver = \"cg\" or \"dense\" with the CUDA backend");
    s.system_values = DeviceArray<double>(backend, s.nnz);
    s.rhs_values = DeviceArray<double>(backend, s.nnz);
    s.lift = DeviceArray<double>(backend, s.n);
    s.inverse_diagonal = DeviceArray<double>(backend, s.n);
    s.rhs = DeviceArray<double>(backend, s.n);
    s.previous_temperature = upload(backend, initial);
    const std::size_t team_rows = options.cg_team_max_rows != TimeOptions::automatic_team_rows
                                      ? options.cg_team_max_rows
                                  : backend.is_cuda() ? TimeOptions::gpu_team_max_rows
                                                      : TimeOptions::automatic_team_rows;
    if (options.solver == LinearSolverKind::cg && s.n <= team_rows) {
      s.team = true;
      s.team_work = DeviceArray<double>(backend, thermal_detail::team_step_vector_count * s.n);
      s.team_status = DeviceArray<double>(backend, thermal_detail::implicit_status_count);
      const std::size_t warps = (s.n + 31) / 32;
      s.team_threads = options.cg_team_threads != 0
                           ? options.cg_team_threads
                           : unsigned(std::min<std::size_t>(team_max_threads, 32 * warps));
      s.projection_vectors = std::clamp(options.cg_projection_vectors, 0, projection_max_vectors);
      s.projection_basis = DeviceArray<double>(backend, 2 * projection_max_vectors * s.n);
      s.projection_guess = DeviceArray<double>(backend, s.n);
      s.projection_count = DeviceArray<double>(backend, 1);
      s.projection_count.set_zero();
      const std::size_t fit = team_max_shared_bytes(backend) / (sizeof(double) * s.n);
      s.team_shared_vectors = int(std::min<std::size_t>(
          fit, std::size_t(std::clamp(options.cg_team_shared_vectors, 0,
                                      thermal_detail::team_step_vector_count))));
    } else if (options.solver == LinearSolverKind::cg) {
      s.pcg = std::make_unique<PcgSolver>(backend, s.row_start.data(), s.column.data(), s.n,
                                          options.cg_check_every, options.cuda_graphs);
    } else if (options.solver == LinearSolverKind::direct) {
      s.direct = std::make_unique<DirectSolver>();
    }
  }
  set_interface_data(empty_interface_data(interface));
  if (options.scheme != TimeScheme::forward_euler && options.solver == LinearSolverKind::dense) {
    // S0 = the system without contact (what set_interface_data just built); the correction may
    // touch every free boundary node.
    std::size_t free_boundary = 0;
    for (std::uint32_t node : interface.boundary_node)
      free_boundary += system.dirichlet[node] ? 0 : 1;
    s.dense = std::make_unique<DenseSolver>(backend, s.host_row_start, s.host_column,
                                            s.system_values.to_host(), free_boundary,
                                            options.dense_memory_limit, options.dense_tile);
    if (options.dense_l2_persisting) s.dense->persist_in_l2();
    for (std::int32_t position : interface.contact_position) {
      const auto next =
          std::upper_bound(s.host_row_start.begin(), s.host_row_start.end(), position);
      s.host_contact_row.push_back(std::int32_t(next - s.host_row_start.begin()) - 1);
      s.host_contact_column.push_back(s.host_column[std::size_t(position)]);
    }
    s.host_term_start = interface.term_start;
    s.host_term_index = interface.term_index;
    s.contact_row = upload(backend, s.host_contact_row);
    s.contact_column = upload(backend, s.host_contact_column);
    s.dense_local = DeviceArray<std::int32_t>(backend, s.n);
    s.dense_update = DeviceArray<double>(backend, free_boundary * free_boundary);
  }
}

ThermalSolver::~ThermalSolver() = default;

const Backend& ThermalSolver::backend() const noexcept { return state_->backend; }

void ThermalSolver::set_interface_data(const coupling::WorkpieceToTool& data) {
  State& s = *state_;
  // Terms are checked on the host (sizes, finite, the contact matrix's diagonal >= 0), then
  // gathered on the device.
  const std::vector<double> terms = pack_segment_terms(s.segments, data);
  s.segment_terms.copy_from_host(terms);
  const double* t = s.segment_terms.data();
  {
    const double* fixed = s.operator_fixed.data();
    double* A = s.operator_values.data();
    forall(s.backend, s.nnz, [=] COSIM_LAMBDA(std::size_t k) { A[k] = fixed[k]; });
    const std::int32_t *position = s.contact_position.data(), *start = s.term_start.data(),
                       *index = s.term_index.data();
    forall(s.backend, s.contact_entries, [=] COSIM_LAMBDA(std::size_t c) {
      double h = 0;
      for (std::int32_t k = start[c]; k < start[c + 1]; ++k) h += t[index[k]];
      A[position[c]] += h;
    });
    const double* load_fixed = s.load_fixed.data();
    double* F = s.load.data();
    forall(s.backend, s.n, [=] COSIM_LAMBDA(std::size_t i) { F[i] = load_fixed[i]; });
    const std::int32_t *load_start = s.load_start.data(), *load_index = s.load_index.data();
    const std::uint32_t* node = s.boundary_node.data();
    forall(s.backend, s.interface_nodes, [=] COSIM_LAMBDA(std::size_t k) {
      double f = 0;
      for (std::int32_t j = load_start[k]; j < load_start[k + 1]; ++j) f += t[load_index[j]];
      F[node[k]] += f;
    });
  }
  const double dt = options_.time_step;
  if (options_.scheme == TimeScheme::forward_euler) {
    // The door checked dt against full contact at the scene's hc (explicit_bound.hpp); the
    // particles' sums can still exceed those integrals a little (a particle's length on a segment
    // shorter than it): then this window's steps are taken in equal sub-steps that are stable.
    const double bound = explicit_stability_bound();
    const double ratio = dt / bound;
    const std::size_t substeps = ratio > 1 ? std::size_t(std::ceil(ratio)) : 1;
    if (substeps > max_explicit_substeps)
      throw NumericalError("window " + std::to_string(data.window_index) +
                           ": the contact terms make the forward-Euler bound " +
                           with_unit(bound, "s") + ", " + count_text(ratio) +
                           " times below fem.time_step = " + with_unit(dt, "s") +
                           ": too stiff for an explicit scheme (a numerical failure); use an "
                           "implicit fem.scheme");
    if (substeps != explicit_substeps_) {
      explicit_substeps_ = substeps;
#if defined(__CUDACC__)
      if (s.explicit_pair) COSIM_CUDA_CHECK(cudaGraphExecDestroy(s.explicit_pair));
      s.explicit_pair = nullptr;  // captured with the old sub-step
#endif
    }
    return;
  }
  // Implicit: rebuild S, B, the lifting and the Jacobi diagonal from A (one pass over rows);
  // earlier solutions no longer span anything useful for the new matrix.
  if (!s.projection_count.empty()) s.projection_count.set_zero();
  const double theta = theta_of(options_.scheme);
  const bool consistent = options_.mass == MassMatrix::consistent;
  const std::int32_t *rs = s.row_start.data(), *col = s.column.data();
  const double *A = s.operator_values.data(), *Mc = s.consistent_mass.data(),
               *mL = s.lumped_mass.data(), *Td = s.dirichlet_temperature.data();
  const std::uint8_t* fixed = s.dirichlet.data();
  double *S = s.system_values.data(), *B = s.rhs_values.data(), *lift = s.lift.data(),
         *inv_diag = s.inverse_diagonal.data();
  forall(s.backend, s.n, [=] COSIM_LAMBDA(std::size_t i) {
    double lifted = 0, diagonal = 1;
    for (std::int32_t k = rs[i]; k < rs[i + 1]; ++k) {
      const std::size_t j = std::size_t(col[k]);
      if (fixed[i]) {
        S[k] = j == i ? 1.0 : 0.0;
        B[k] = 0;
        continue;
      }
      const double mass = consistent ? Mc[k] : (j == i ? mL[i] : 0.0);
      const double system = mass / dt + theta * A[k];
      B[k] = mass / dt - (1 - theta) * A[k];
      if (fixed[j]) {
        lifted += system * Td[j];
        S[k] = 0;
      } else {
        S[k] = system;
        if (j == i) diagonal = system;
      }
    }
    lift[i] = lifted;
    inv_diag[i] = 1.0 / diagonal;
  });
  if (s.direct) {
    const std::vector<double> host_system = s.system_values.to_host();
    s.direct->factor(s.host_row_start, s.host_column, host_system);
  }
  if (s.dense) update_dense(terms);
}

// The rows P of this window: the free nodes with a nonzero contact term towards a free node (by
// the symmetry of the gather map, P is closed under those couplings). Then U on the backend.
void ThermalSolver::update_dense(const std::vector<double>& terms) {
  State& s = *state_;
  std::vector<std::uint8_t> in_contact(s.n, 0);
  for (std::size_t c = 0; c < s.host_contact_row.size(); ++c) {
    const auto i = std::size_t(s.host_contact_row[c]), j = std::size_t(s.host_contact_column[c]);
    if (s.host_dirichlet[i] || s.host_dirichlet[j]) continue;
    double h = 0;
    for (std::int32_t t = s.host_term_start[c]; t < s.host_term_start[c + 1]; ++t)
      h += terms[std::size_t(s.host_term_index[t])];
    if (h != 0) in_contact[i] = 1;
  }
  std::vector<std::uint32_t> rows;
  for (std::size_t i = 0; i < s.n; ++i)
    if (in_contact[i]) rows.push_back(std::uint32_t(i));
  const std::uint32_t* device_rows = s.dense->begin_update(rows);
  thermal_detail::build_contact_update(
      s.backend,
      {s.host_contact_row.size(), s.contact_row.data(), s.contact_column.data(),
       s.term_start.data(), s.term_index.data()},
      s.segment_terms.data(), s.n, device_rows, rows.size(), s.dense_local.data(),
      theta_of(options_.scheme), s.dense_update.data());
  s.dense->finish_update(s.dense_update.data());
}

double ThermalSolver::explicit_stability_bound() const {
  const State& s = *state_;
  const std::vector<double> A = s.operator_values.to_host();
  double rate = 0;  // max over free rows of sum_j |A_ij| / m_i, free columns only
  for (std::size_t i = 0; i < s.n; ++i) {
    if (s.host_dirichlet[i]) continue;
    double row = 0;
    for (std::int32_t k = s.host_row_start[i]; k < s.host_row_start[i + 1]; ++k)
      if (!s.host_dirichlet[s.host_column[k]]) row += std::abs(A[k]);
    rate = std::max(rate, row / s.host_lumped_mass[i]);
  }
  return rate > 0 ? 2.0 / rate : INFINITY;
}

void ThermalSolver::advance(std::size_t steps) {
  State& s = *state_;
  const double dt = options_.time_step;
  if (options_.scheme == TimeScheme::forward_euler) {
    advance_explicit(steps * explicit_substeps_, dt / double(explicit_substeps_));
    steps_ += steps;
    time_ += double(steps) * dt;
    return;
  }
  const double theta = theta_of(options_.scheme);
  if (s.team) {
    advance_on_team(steps);
    return;
  }
  if (s.dense) {
    advance_dense(steps);
    return;
  }
  const thermal_detail::ThetaRhs rhs_operator = s.rhs_operator();
  for (std::size_t step = 0; step < steps; ++step) {
    s.accumulate_heat(s.temperature.data(), (1 - theta) * dt);
    const double* T = s.temperature.data();
    double *rhs = s.rhs.data(), *guess = s.next_temperature.data(),
           *previous = s.previous_temperature.data();
    // The right-hand side, and the solve's initial guess by linear extrapolation in time.
    forall(s.backend, s.n, [=] COSIM_LAMBDA(std::size_t i) {
      guess[i] = 2 * T[i] - previous[i];
      rhs[i] = thermal_detail::theta_rhs_row(rhs_operator, i, T);
    });
    if (s.direct) {
      s.backend.synchronize();
      s.direct->solve(std::span<const double>(s.rhs.data(), s.n), std::span<double>(guess, s.n));
    } else {
      const PcgResult result =
          s.pcg->solve(s.system_values.data(), s.inverse_diagonal.data(), s.rhs.data(), guess,
                       options_.cg_tolerance, options_.cg_max_iterations);
      linear_iterations_ += std::uint64_t(result.iterations);
    }
    double* current = s.temperature.data();
    forall(s.backend, s.n, [=] COSIM_LAMBDA(std::size_t i) {
      previous[i] = current[i];
      current[i] = guess[i];
    });
    s.accumulate_heat(s.temperature.data(), theta * dt);
  }
  steps_ += steps;
  time_ += double(steps) * dt;
}

// `steps` forward-Euler steps of dt (two per CUDA graph launch on the GPU).
void ThermalSolver::advance_explicit(std::size_t steps, double dt) {
  State& s = *state_;
  double* a = s.temperature.data();
  double* b = s.next_temperature.data();
  std::size_t pairs = steps / 2;
#if defined(__CUDACC__)
  if (s.backend.is_cuda() && options_.cuda_graphs && pairs > 0) {
    auto stream = static_cast<cudaStream_t>(s.backend.stream());
    if (!s.explicit_pair) {
      cudaGraph_t graph = nullptr;
      COSIM_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
      s.explicit_step(a, b, dt);
      s.explicit_step(b, a, dt);
      COSIM_CUDA_CHECK(cudaStreamEndCapture(stream, &graph));
      COSIM_CUDA_CHECK(cudaGraphInstantiate(&s.explicit_pair, graph, 0));
      COSIM_CUDA_CHECK(cudaGraphDestroy(graph));
    }
    for (; pairs > 0; --pairs) COSIM_CUDA_CHECK(cudaGraphLaunch(s.explicit_pair, stream));
  }
#endif
  for (; pairs > 0; --pairs) {
    s.explicit_step(a, b, dt);
    s.explicit_step(b, a, dt);
  }
  if (steps % 2 == 1) {
    s.explicit_step(a, b, dt);
    s.temperature.copy_from(s.next_temperature);
  }
}

void ThermalSolver::advance_dense(std::size_t steps) {
  State& s = *state_;
  const double dt = options_.time_step, theta = theta_of(options_.scheme);
  if (steps == 0) return;
  // Step 0 books (1 - theta) dt before; step m > 0 books dt at its start temperature (the theta dt
  // after step m - 1 and the (1 - theta) dt before step m, both at T^m); the last step's theta dt
  // after is booked at the end, so the books are whole between advances (take_heat_in, new
  // contact data).
  auto step = [&](int kind) {
    thermal_detail::dense_step(s.backend, s.rhs_operator(), s.segment_view(), s.n,
                               s.temperature.data(), s.rhs.data(), *s.dense,
                               kind == 0 ? (1 - theta) * dt : dt);
  };
  std::size_t done = 0;
#if defined(__CUDACC__)
  // The step's launches read every size and pointer from memory that stays put (the correction's
  // row count included), so these two graphs serve every window.
  if (s.backend.is_cuda() && options_.cuda_graphs) {
    auto stream = static_cast<cudaStream_t>(s.backend.stream());
    for (; done < steps; ++done) {
      const int kind = done == 0 ? 0 : 1;
      if (!s.dense_step[kind]) {
        cudaGraph_t graph = nullptr;
        COSIM_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
        step(kind);
        COSIM_CUDA_CHECK(cudaStreamEndCapture(stream, &graph));
        s.dense->apply_l2_window(graph);
        COSIM_CUDA_CHECK(cudaGraphInstantiate(&s.dense_step[kind], graph, 0));
        COSIM_CUDA_CHECK(cudaGraphDestroy(graph));
      }
      COSIM_CUDA_CHECK(cudaGraphLaunch(s.dense_step[kind], stream));
    }
  }
#endif
  for (; done < steps; ++done) step(done == 0 ? 0 : 1);
  s.accumulate_heat(s.temperature.data(), theta * dt);
  steps_ += steps;
  time_ += double(steps) * dt;
}

double ThermalSolver::linear_setup_seconds() const noexcept {
  return state_->dense ? state_->dense->setup_seconds() : 0.0;
}

void ThermalSolver::advance_on_team(std::size_t steps) {
  State& s = *state_;
  const thermal_detail::ImplicitTeam team{
      {s.n, s.row_start.data(), s.column.data(), s.system_values.data()},
      s.rhs_operator(),
      s.inverse_diagonal.data(),
      s.temperature.data(),
      s.previous_temperature.data(),
      s.rhs.data(),
      {s.n, s.projection_vectors, s.projection_basis.data(),
       s.projection_basis.data() + projection_max_vectors * s.n},
      s.projection_guess.data(),
      s.projection_count.data(),
      s.team_work.data(),
      s.team_shared_vectors,
      s.segment_view(),
      options_.time_step,
      theta_of(options_.scheme),
      options_.cg_tolerance,
      options_.cg_max_iterations,
      steps,
      s.team_status.data()};
  thermal_detail::implicit_steps_on_team(s.backend, team, s.team_threads,
                                         std::size_t(s.team_shared_vectors) * s.n * sizeof(double));
  double status[thermal_detail::implicit_status_count];
  s.team_status.copy_to_host(std::span<double>(status, thermal_detail::implicit_status_count));
  const auto done = std::size_t(status[1]);
  linear_iterations_ += std::uint64_t(status[0]);
  steps_ += done;
  time_ += double(done) * options_.time_step;
  if (status[2] != 0) {
    throw NumericalError(
        "conjugate gradients did not converge at time step " + std::to_string(steps_ + 1) +
        " (t = " + with_unit(time_ + options_.time_step, "s") + "): relative residual " +
        with_unit(status[3], "") + " after " + std::to_string(int(status[4])) +
        " iterations (tolerance " + with_unit(options_.cg_tolerance, "") + ", limit " +
        std::to_string(options_.cg_max_iterations) + ")");
  }
}

void ThermalSolver::set_temperature(const std::vector<double>& temperature) {
  State& s = *state_;
  if (temperature.size() != s.n)
    throw InternalError("set_temperature: " + std::to_string(temperature.size()) + " values for " +
                        std::to_string(s.n) + " nodes");
  s.temperature.copy_from_host(temperature);
  const double* Td = s.dirichlet_temperature.data();
  const std::uint8_t* fixed = s.dirichlet.data();
  double* T = s.temperature.data();
  forall(s.backend, s.n, [=] COSIM_LAMBDA(std::size_t i) {
    if (fixed[i]) T[i] = Td[i];
  });
  s.next_temperature.copy_from(s.temperature);
  if (!s.previous_temperature.empty()) s.previous_temperature.copy_from(s.temperature);
}

std::vector<double> ThermalSolver::temperature() const { return state_->temperature.to_host(); }

std::vector<double> ThermalSolver::boundary_temperature() const {
  const State& s = *state_;
  const std::vector<double> T = s.temperature.to_host();
  const std::vector<std::uint32_t> nodes = s.boundary_node.to_host();
  std::vector<double> out(nodes.size());
  for (std::size_t k = 0; k < nodes.size(); ++k) out[k] = T[nodes[k]];
  return out;
}

double ThermalSolver::internal_energy() const {
  State& s = *state_;
  const double *m = s.lumped_mass.data(), *T = s.temperature.data();
  double* product = s.scratch.data();
  forall(s.backend, s.n, [=] COSIM_LAMBDA(std::size_t i) { product[i] = m[i] * T[i]; });
  return reduce_sum(s.backend, product, s.n);
}

double ThermalSolver::take_heat_in() {
  State& s = *state_;
  const double heat = reduce_sum(s.backend, s.segment_heat.data(), s.segments);
  s.segment_heat.set_zero();
  return heat;
}

}  // namespace cosim::fem
