// fem_solver as the coupling's tool partner, driven through a whole run by a workpiece written
// here on the protocol's WorkpieceSession: the interface is the mesh's closed counter-clockwise
// boundary; each window's answer carries, for backward Euler with one step per window, exactly
// the heat that the loads imply at the returned boundary temperatures, and (insulated tool) the
// internal energy grows by that heat; the run ends with exit code 0 and its summary.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "cosim/core/scene.hpp"
#include "cosim/coupling/session.hpp"
#include "test_paths.hpp"

extern char** environ;
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace cosim::coupling;

namespace {

constexpr double dt = 2e-6, hc = 1e6, workpiece_temperature = 900, friction_flux = 1e7;

fs::path scratch() { return cosim::fem::testing::scratch_dir("cosim_fem_partner_test"); }

bool have_gmsh() { return std::system("gmsh --version > /dev/null 2>&1") == 0; }

pid_t spawn(const std::vector<std::string>& arguments) {
  std::vector<char*> argv;
  for (const auto& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

int wait_for(pid_t pid, std::chrono::seconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  int status = 0;
  while (std::chrono::steady_clock::now() < until) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -2;
}

// The loads a uniform contact (hc to a workpiece at T_wp, friction flux q) puts on every
// segment that may touch, with the exact P1 edge weights.
WorkpieceToTool loads_for(const InterfaceDefinition& d, std::uint64_t window) {
  WorkpieceToTool w;
  w.window_index = window;
  w.start_time = double(window) * dt;
  w.length = dt;
  for (std::size_t s = 0; s < d.segment_count(); ++s) {
    const std::uint32_t a = d.segment_nodes[2 * s], b = d.segment_nodes[2 * s + 1];
    const double length = std::hypot(d.node_x[b] - d.node_x[a], d.node_y[b] - d.node_y[a]);
    const double on = d.segment_may_contact[s] ? 1.0 : 0.0;
    w.contact_matrix_aa.push_back(on * hc * length / 3);
    w.contact_matrix_ab.push_back(on * hc * length / 6);
    w.contact_matrix_bb.push_back(on * hc * length / 3);
    w.weighted_temperature_a.push_back(on * hc * workpiece_temperature * length / 2);
    w.weighted_temperature_b.push_back(on * hc * workpiece_temperature * length / 2);
    w.friction_heat_a.push_back(on * friction_flux * length / 2);
    w.friction_heat_b.push_back(on * friction_flux * length / 2);
  }
  return w;
}

double heat_rate(const InterfaceDefinition& d, const WorkpieceToTool& w,
                 const std::vector<double>& T) {
  double q = 0;
  for (std::size_t s = 0; s < d.segment_count(); ++s) {
    const double ta = T[d.segment_nodes[2 * s]], tb = T[d.segment_nodes[2 * s + 1]];
    q += w.weighted_temperature_a[s] + w.weighted_temperature_b[s] + w.friction_heat_a[s] +
         w.friction_heat_b[s] - (w.contact_matrix_aa[s] * ta + w.contact_matrix_ab[s] * tb) -
         (w.contact_matrix_ab[s] * ta + w.contact_matrix_bb[s] * tb);
  }
  return q;
}

// The tool's scene (backward Euler, direct solver, one step of dt a window) with `fem_extra` keys
// in [fem] and `tail` after it; its file.
fs::path write_partner_scene(const fs::path& dir, const std::string& fem_extra,
                             const std::string& tail = "") {
  const fs::path file = dir / "partner.toml";
  std::ofstream(file) << "name = \"partner_test\"\n"
                         "[tool]\nmesh_size_edge = 20e-6\nmesh_size_far = 150e-6\n"
                         "mesh_cache = \""
                      << (dir / "cache").string()
                      << "\"\n"
                         "[tool.material]\n"
                         "[fem]\nbackend = \"cpu\"\nscheme = \"backward_euler\"\n"
                         "solver = \"direct\"\n"
                      << fem_extra << "time_step = " << dt << "\n"
                      << tail;
  return file;
}

// fem_solver as the tool on an ipc endpoint in dir; its pid.
pid_t start_tool(const fs::path& dir, const fs::path& scene_file, const std::string& endpoint) {
  return spawn({cosim::testing::sibling_executable(FEM_SOLVER_PATH), "--scene", scene_file.string(),
                "--endpoint", endpoint, "--out", (dir / "out").string(), "--log-level", "warn"});
}

// The test's workpiece side: connect options (the tool meshes first) and identity.
ChannelOptions workpiece_options(const std::string& endpoint) {
  ChannelOptions options;
  options.endpoint = endpoint;
  options.role = ChannelRole::connect;
  options.connect_deadline = std::chrono::milliseconds(30000);
  options.receive_deadline = std::chrono::milliseconds(20000);
  return options;
}
SolverIdentity workpiece_identity(std::uint64_t scene_hash) {
  SolverIdentity self;
  self.solver_name = "test_workpiece";
  self.role = SolverRole::workpiece;
  self.scene_hash = scene_hash;
  return self;
}

}  // namespace

TEST(FemSolverPartner, AnswersAWorkpieceThroughAWholeRun) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  const fs::path dir = scratch();
  const fs::path scene_file = write_partner_scene(dir, "", "[fem.boundary]\ndirichlet = \"\"\n");
  const std::uint64_t hash = cosim::Scene::from_file(scene_file.string()).canonical_hash();
  const std::string endpoint = "ipc://" + (dir / "tool.sock").string();
  const pid_t tool = start_tool(dir, scene_file, endpoint);
  ASSERT_GT(tool, 0);
  const ChannelOptions options = workpiece_options(endpoint);
  const SolverIdentity self = workpiece_identity(hash);
  {
    WorkpieceSession session(options, self);
    const SolverIdentity partner = session.handshake();
    EXPECT_EQ(partner.solver_name, "fem_solver");
    const InterfaceDefinition d = session.receive_interface();
    ASSERT_GT(d.segment_count(), 10u);
    double area = 0;
    std::size_t contact = 0;
    for (std::size_t s = 0; s < d.segment_count(); ++s) {
      const std::uint32_t a = d.segment_nodes[2 * s], b = d.segment_nodes[2 * s + 1];
      area += 0.5 * (d.node_x[a] * d.node_y[b] - d.node_x[b] * d.node_y[a]);
      contact += d.segment_may_contact[s];
      EXPECT_EQ(d.segment_nodes[2 * ((s + 1) % d.segment_count())], b) << "a closed chain";
    }
    EXPECT_GT(area, 0.5e-6) << "counter-clockwise, about 1 mm x 1 mm";
    EXPECT_GT(contact, 0u);
    EXPECT_LT(contact, d.segment_count());
    double previous_energy = 0;
    for (std::uint64_t k = 0; k < 20; ++k) {
      const WorkpieceToTool loads = loads_for(d, k);
      session.send_window(loads);
      const ToolToWorkpiece result = session.receive_window_result();
      ASSERT_EQ(result.boundary_temperature.size(), d.node_count());
      for (double t : result.boundary_temperature) ASSERT_GE(t, 300 - 1e-9);
      // Backward Euler, one step per window: the heat taken is dt q(T at the window's end).
      const double expected = dt * heat_rate(d, loads, result.boundary_temperature);
      EXPECT_NEAR(result.heat_into_tool, expected, 1e-9 * std::abs(expected)) << "window " << k;
      if (k > 0) {
        EXPECT_NEAR(result.tool_internal_energy - previous_energy, result.heat_into_tool,
                    1e-8 * std::abs(result.heat_into_tool))
            << "window " << k;
      }
      previous_energy = result.tool_internal_energy;
    }
    session.finish();
  }
  EXPECT_EQ(wait_for(tool, std::chrono::seconds(30)), 0);
  std::ifstream summary_file(dir / "out" / "summary.json");
  ASSERT_TRUE(summary_file.good());
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary["windows"], 20);
  EXPECT_EQ(summary["mode"], "tool_partner");
}

// A window that does not fit the scene (more steps than fem.max_steps_per_window, or a length of
// 1e300 s) is refused as a protocol error (exit 3, Abort to the partner), not computed for
// minutes or answered after 0 steps.
TEST(FemSolverPartner, AWindowOfTooManyStepsIsRefused) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  const fs::path dir = scratch();
  const fs::path scene_file = write_partner_scene(dir, "max_steps_per_window = 1000\n");
  const std::uint64_t hash = cosim::Scene::from_file(scene_file.string()).canonical_hash();
  for (const double length : {1001 * dt, 1e300}) {
    const std::string endpoint = "ipc://" + (dir / "tool.sock").string();
    const pid_t tool = start_tool(dir, scene_file, endpoint);
    ASSERT_GT(tool, 0);
    const ChannelOptions options = workpiece_options(endpoint);
    const SolverIdentity self = workpiece_identity(hash);
    bool refused = false;
    {
      WorkpieceSession session(options, self);
      session.handshake();
      const InterfaceDefinition d = session.receive_interface();
      WorkpieceToTool loads = loads_for(d, 0);
      loads.length = length;
      session.send_window(loads);
      try {
        session.receive_window_result();
      } catch (const std::exception& error) {
        refused = std::string(error.what()).find("fem.max_steps_per_window") != std::string::npos;
        EXPECT_TRUE(refused) << error.what();
      }
    }
    EXPECT_TRUE(refused) << "window of " << length << " s";
    EXPECT_EQ(wait_for(tool, std::chrono::seconds(30)), 3) << "window of " << length << " s";
  }
}
