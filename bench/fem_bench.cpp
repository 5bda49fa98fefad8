// FEM benchmark: time per step of the tool's heat equation, explicit (forward Euler) and implicit
// (Crank-Nicolson by the team CG, the multi-kernel PCG, Eigen's Cholesky on the CPU, and the dense
// solver), per step and per window (new contact data + one step), on the paper's tool mesh size
// (about 2,700 nodes) and meshes 10x and 100x finer, CPU and GPU on the same mesh in the same run;
// and optionally the Appendix A1 square for many increments.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/fem/assembly.hpp"
#include "cosim/fem/dense_solver.hpp"
#include "cosim/fem/mesh.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "cosim/fem/tool_mesh.hpp"

#if defined(_OPENMP)
#include <omp.h>
#endif

using namespace cosim;
using namespace cosim::fem;

namespace {

struct Problem {
  std::string name;
  TriangleMesh mesh;
  AssembledSystem system;
  ToolInterface interface;
  coupling::WorkpieceToTool data;
  coupling::WorkpieceToTool next_data;  // the same faces in contact, other values (a new window)
};

// The paper's tool (gamma 0, alpha 11 deg, r 5 um, 1 mm x 1 mm), element sizes divided by
// sqrt(refinement) so the node count grows about `refinement` times (2,716 nodes at 1).
ToolGeometry bench_geometry(double refinement) {
  ToolGeometry g;
  g.clearance_angle = 11 * std::numbers::pi / 180;
  g.mesh_size_edge = 3.5e-6 / std::sqrt(refinement);
  g.mesh_size_far = 20.5e-6 / std::sqrt(refinement);
  g.mesh_grading = 0.1;
  return g;
}

Problem tool_problem(double refinement, const std::string& cache) {
  Problem p;
  p.name = "tool x" + std::to_string(int(refinement));
  p.mesh = read_msh41(generate_tool_mesh(bench_geometry(refinement), cache));
  const ThermalMaterial wc;
  p.system =
      assemble(p.mesh, wc, {p.mesh.require_group("top"), p.mesh.require_group("back")}, 300, {});
  p.interface = make_interface(
      p.mesh, p.system.pattern,
      {p.mesh.require_group("rake"), p.mesh.require_group("edge"), p.mesh.require_group("flank")});
  p.data = empty_interface_data(p.interface);
  p.next_data = p.data;
  for (const char* group : {"rake", "edge"}) {
    add_prescribed_contact(p.mesh, p.interface, p.mesh.require_group(group), 1e6, 900, 2e7, p.data);
    add_prescribed_contact(p.mesh, p.interface, p.mesh.require_group(group), 1.1e6, 950, 2.2e7,
                           p.next_data);
  }
  return p;
}

struct Timing {
  double seconds_per_step = 0;  // per window when timing windows
  double iterations_per_step = 0;
  double setup_seconds = 0;  // the linear solver's host setup (dense: the inverse)
};

// Times `steps` steps after a warm-up, in one advance() (per_call = 0) or in calls of per_call
// steps each (as a coupled run advances one window at a time). new_window: each call of one step
// is a window, preceded by new contact data (alternately next_data and data).
Timing time_steps(const Backend& backend, const Problem& p, TimeOptions options, std::size_t steps,
                  std::size_t per_call, bool new_window = false) {
  ThermalSolver solver(backend, p.mesh, p.system, p.interface, options, 300);
  solver.set_interface_data(p.data);
  solver.advance(std::max<std::size_t>(2, steps / 10));  // warm-up (and CUDA graph capture)
  backend.synchronize();
  const std::uint64_t iterations_before = solver.linear_iterations();
  const auto start = std::chrono::steady_clock::now();
  if (new_window)
    for (std::size_t done = 0; done < steps; ++done) {
      solver.set_interface_data(done % 2 == 0 ? p.next_data : p.data);
      solver.advance(1);
    }
  else if (per_call == 0)
    solver.advance(steps);
  else
    for (std::size_t done = 0; done < steps; done += per_call)
      solver.advance(std::min(per_call, steps - done));
  backend.synchronize();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return {seconds / double(steps),
          double(solver.linear_iterations() - iterations_before) / double(steps),
          solver.linear_setup_seconds()};
}

int host_threads() {
#if defined(_OPENMP)
  return omp_get_max_threads();
#else
  return 1;
#endif
}

double explicit_bound(const Problem& p) {
  TimeOptions probe{TimeScheme::forward_euler, MassMatrix::lumped, LinearSolverKind::cg, 1e-15};
  ThermalSolver solver(Backend::cpu(), p.mesh, p.system, p.interface, probe, 300);
  solver.set_interface_data(p.data);
  return solver.explicit_stability_bound();
}

void a1_run(const Backend& backend, std::size_t increments) {
  const double side = 10e-3;
  const TriangleMesh mesh = structured_rectangle(side, side, 20, 20);
  const AssembledSystem system =
      assemble(mesh, ThermalMaterial{}, {mesh.require_group("bottom")}, 500, {});
  const ToolInterface interface = make_interface(mesh, system.pattern, {});
  TimeOptions options{TimeScheme::forward_euler, MassMatrix::lumped, LinearSolverKind::cg, 1e-3};
  ThermalSolver solver(backend, mesh, system, interface, options, 300);
  const auto start = std::chrono::steady_clock::now();
  solver.advance(increments);
  backend.synchronize();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::vector<double> T = solver.temperature();
  std::size_t a = 0;
  for (std::size_t i = 0; i < mesh.node_count(); ++i)
    if (mesh.x[i] == 0 && mesh.y[i] == side) a = i;
  std::printf(
      "A1 IBVP (10 mm WC square, 441 nodes, dt = 1 ms), %zu increments on %s: "
      "T(node A) = %.9f K at t = %.0f s, %.3f s wall, %.3f us per increment\n",
      increments, backend.description().c_str(), T[a], solver.time(), seconds,
      1e6 * seconds / double(increments));
}

}  // namespace

int main(int argc, char** argv) {
  return run_guarded("fem_bench", [&]() -> int {
    CLI::App app{"fem_bench: time per step of the FEM tool solver, CPU against GPU"};
    std::string backends = "auto", cache = default_mesh_cache();
    std::vector<double> refinements = {1, 10, 100};
    std::size_t explicit_steps = 2000, implicit_steps = 200, a1_increments = 0;
    double implicit_factor = 100, cg_tolerance = 1e-12;
    std::vector<int> shared_vectors = {TimeOptions{}.cg_team_shared_vectors};
    std::vector<unsigned> team_threads = {0};
    int projection_vectors = TimeOptions{}.cg_projection_vectors;
    std::vector<std::string> solvers = {"cg", "direct", "dense"};
    std::size_t windows = 20;
    double dense_memory_limit = double(TimeOptions{}.dense_memory_limit);
    std::vector<unsigned> dense_tiles = {0};
    app.add_option("--backends", backends, "cpu, cuda, or auto (cpu, and cuda when present)");
    app.add_option("--refinements", refinements, "node-count factors over the paper's tool mesh");
    app.add_option("--explicit-steps", explicit_steps, "timed forward-Euler steps per case");
    app.add_option("--implicit-steps", implicit_steps, "timed Crank-Nicolson steps per case");
    app.add_option("--implicit-dt-factor", implicit_factor,
                   "implicit dt in units of the explicit bound");
    app.add_option("--a1-increments", a1_increments,
                   "also run the A1 square for this many increments");
    app.add_option("--mesh-cache", cache, "folder of generated meshes");
    int device = 0;
    cosim::add_device_options(app, device);
    app.add_option("--cg-tolerance", cg_tolerance,
                   "relative residual of the implicit solves (the scene default: 1e-12)");
    app.add_option("--projection-vectors", projection_vectors,
                   "team CG initial guesses: earlier solutions projected on (0: extrapolation)");
    app.add_option("--team-threads", team_threads,
                   "team CG on the GPU: threads of the block (0: automatic; a list runs each)")
        ->delimiter(',');
    app.add_option("--team-shared-vectors", shared_vectors,
                   "team CG on the GPU: work vectors in shared memory (0 ... 6; a list runs each)")
        ->delimiter(',');
    app.add_option("--solvers", solvers,
                   "implicit solvers to time side by side: cg (team and multi-kernel), direct "
                   "(Cholesky, CPU), dense")
        ->delimiter(',')
        ->check(CLI::IsMember({"cg", "direct", "dense"}));
    app.add_option("--windows", windows,
                   "timed windows (new contact data + one step) per solver and case");
    app.add_option("--dense-memory-limit", dense_memory_limit,
                   "[B] the dense solver's operator limit (larger meshes skip it)");
    app.add_option("--dense-tile", dense_tiles,
                   "dense solver: edge of the inverse's tiles, 16, 32 or 64 (0: automatic, 64; a "
                   "list runs each)")
        ->delimiter(',')
        ->check(CLI::IsMember({0u, 16u, 32u, 64u}));
    bool dense_l2 = false;
    app.add_flag("--dense-l2-persisting", dense_l2,
                 "dense solver on CUDA: also time it with its inverse in persisting L2");
    bool generate_only = false;
    app.add_flag(
        "--generate-only", generate_only,
        "only mesh the tools into --mesh-cache (run where gmsh is, then carry the folder)");
    if (const auto stop = cosim::parse_command_line(app, argc, argv)) return *stop;
    setup_logging("fem_bench", "warn");
    if (generate_only) {
      for (double refinement : refinements)
        std::printf("%s\n", generate_tool_mesh(bench_geometry(refinement), cache).c_str());
      return 0;
    }
    std::vector<Backend> list;
    if (backends != "cuda") list.push_back(Backend::cpu());
    if (backends == "cuda" || (backends == "auto" && cuda_compiled() && cuda_device_count() > 0))
      list.push_back(Backend::cuda(device));
    for (const auto& b : list)
      std::printf("backend %s: %s\n", to_string(b.kind()), b.description().c_str());
    std::printf("implicit solves to a relative residual of %.3g\n", cg_tolerance);
    const auto wanted = [&](const char* solver) {
      return std::find(solvers.begin(), solvers.end(), solver) != solvers.end();
    };
    std::printf("times per step; rows \"per window\": per window (new contact data + one step)\n");
    std::printf("\n%-10s %8s %9s  %-34s %-5s %14s %10s\n", "mesh", "nodes", "nonzeros", "scheme",
                "on", "time [us]", "CG it/step");
    for (double refinement : refinements) {
      const Problem p = tool_problem(refinement, cache);
      const double bound = explicit_bound(p);
      struct Case {
        std::string label;
        TimeOptions options;
        std::size_t steps;
        bool cpu_only;
        std::size_t per_call = 0;
        bool gpu_only = false;    // the GPU's launch shapes beyond the first (the CPU ignores them)
        bool new_window = false;  // time per window: new contact data + one step
      };
      TimeOptions fe{TimeScheme::forward_euler, MassMatrix::lumped, LinearSolverKind::cg,
                     0.9 * bound};
      TimeOptions cn{TimeScheme::crank_nicolson, MassMatrix::consistent, LinearSolverKind::cg,
                     implicit_factor * bound};
      cn.cg_tolerance = cg_tolerance;
      cn.cg_projection_vectors = projection_vectors;
      TimeOptions team = cn, multi = cn, direct = cn, dense = cn;
      team.cg_team_max_rows = p.mesh.node_count();
      multi.cg_team_max_rows = 0;
      direct.solver = LinearSolverKind::direct;
      dense.solver = LinearSolverKind::dense;
      dense.dense_memory_limit = std::size_t(dense_memory_limit);
      std::vector<Case> cases = {{"forward Euler", fe, explicit_steps, false}};
      for (unsigned threads : wanted("cg") ? team_threads : std::vector<unsigned>{})
        for (int vectors : shared_vectors) {
          team.cg_team_shared_vectors = vectors;
          team.cg_team_threads = threads;
          cases.push_back({"CN, team CG, " +
                               (threads ? std::to_string(threads) + " thr, " : std::string()) +
                               "shared " + std::to_string(vectors),
                           team, implicit_steps, false, 0, cases.size() > 1});
        }
      team.cg_team_shared_vectors = shared_vectors.front();
      team.cg_team_threads = team_threads.front();
      if (wanted("cg")) {
        cases.push_back({"CN, team CG, 1 step/call", team, implicit_steps, false, 1});
        cases.push_back({"CN, team CG, per window", team, windows, false, 1, false, true});
        cases.push_back({"CN, multi-kernel PCG", multi, implicit_steps, false});
      }
      if (wanted("direct")) {
        cases.push_back({"CN, Cholesky", direct, implicit_steps, true});
        cases.push_back({"CN, Cholesky, per window", direct, windows, true, 1, false, true});
      }
      std::size_t free_boundary = 0;
      for (std::uint32_t node : p.interface.boundary_node)
        free_boundary += p.system.dirichlet[node] ? 0 : 1;
      const std::size_t dense_bytes = DenseSolver::memory_bytes(
          p.mesh.node_count(), free_boundary,
          dense_tiles.front() ? dense_tiles.front() : cosim::fem::default_symmetric_tile_edge);
      char dense_note[300] = "";
      if (wanted("dense") && dense_bytes > dense.dense_memory_limit) {
        std::snprintf(dense_note, sizeof dense_note,
                      "%-10s %8zu %9zu  %-34s skipped: its operator needs %.0f MB, above the "
                      "limit of %.0f MB (--dense-memory-limit)\n",
                      p.name.c_str(), p.mesh.node_count(), p.system.pattern.nonzeros(), "CN, dense",
                      1e-6 * double(dense_bytes), 1e-6 * double(dense.dense_memory_limit));
      } else if (wanted("dense")) {
        for (unsigned edge : dense_tiles) {
          dense.dense_tile = edge;
          cases.push_back({"CN, dense" + (edge ? ", tile " + std::to_string(edge) : std::string()),
                           dense, implicit_steps, false, 0});
        }
        dense.dense_tile = dense_tiles.front();
        cases.push_back({"CN, dense, 1 step/call", dense, implicit_steps, false, 1});
        cases.push_back({"CN, dense, per window", dense, windows, false, 1, false, true});
        if (dense_l2) {
          TimeOptions persisting = dense;
          persisting.dense_l2_persisting = true;
          cases.push_back({"CN, dense, L2 persisting", persisting, implicit_steps, false, 0, true});
        }
      }
      for (const Case& c : cases) {
        std::vector<double> per_backend;
        for (const Backend& backend : list) {
          if ((c.cpu_only && backend.is_cuda()) || (c.gpu_only && !backend.is_cuda())) continue;
          const Timing t = time_steps(backend, p, c.options, c.steps, c.per_call, c.new_window);
          per_backend.push_back(t.seconds_per_step);
          std::printf("%-10s %8zu %9zu  %-34s %-5s %14.3f %10.1f\n", p.name.c_str(),
                      p.mesh.node_count(), p.system.pattern.nonzeros(), c.label.c_str(),
                      to_string(backend.kind()), 1e6 * t.seconds_per_step, t.iterations_per_step);
          if (t.setup_seconds > 0 && c.per_call == 0)
            std::printf(
                "%-10s %8s %9s  %-34s %-5s setup (host inverse, %d threads): %.3f s, "
                "operator %.1f MB\n",
                "", "", "", c.label.c_str(), to_string(backend.kind()), host_threads(),
                t.setup_seconds,
                1e-6 * double(DenseSolver::memory_bytes(
                           p.mesh.node_count(), free_boundary,
                           c.options.dense_tile ? c.options.dense_tile
                                                : cosim::fem::default_symmetric_tile_edge)));
        }
        if (per_backend.size() == 2)
          std::printf("%-10s %8s %9s  %-34s %-5s %13.2fx\n", "", "", "", c.label.c_str(), "cpu/gpu",
                      per_backend[0] / per_backend[1]);
      }
      std::fputs(dense_note, stdout);
      std::printf("%-10s explicit stability bound %.4g s; implicit dt = %.4g s\n", "", bound,
                  implicit_factor * bound);
    }
    if (a1_increments > 0)
      for (const Backend& backend : list) a1_run(backend, a1_increments);
    return 0;
  });
}
