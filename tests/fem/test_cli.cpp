// The fem_solver executable: bad scenes and command lines exit with code 2 and a message naming
// the problem; a small standalone run exits 0 and writes the output contract's files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cosim/core/scene.hpp"
#include "cosim/fem/fem_config.hpp"
#include "scratch_dir.hpp"
#include "test_paths.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scratch() { return cosim::fem::testing::scratch_dir("cosim_fem_cli_test"); }

struct ProcessResult {
  int code = -1;
  std::string output;
};

ProcessResult run(const std::string& arguments) {
  // One OpenMP thread: these meshes are tiny and the test machine is shared (see fem_cases.cpp).
  const std::string command = "OMP_NUM_THREADS=1 " +
                              cosim::testing::sibling_executable(FEM_SOLVER_PATH) + " " +
                              arguments + " 2>&1";
  ProcessResult result;
  std::FILE* pipe = ::popen(command.c_str(), "r");
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) result.output += buffer;
  const int status = ::pclose(pipe);
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// A coarse tool (quick to mesh), prescribed heating on the rake face; `extra` appended to [fem].
std::string scene(const std::string& fem_extra, const std::string& tail = "") {
  return "name = \"cli_test\"\n"
         "[tool]\nmesh_size_edge = 20e-6\nmesh_size_far = 150e-6\nmesh_cache = \"" +
         (scratch() / "cache").string() +
         "\"\n"
         "[tool.material]\n"
         "[fem]\nbackend = \"cpu\"\nend_time = 2e-5\noutput_interval = 5e-6\n" +
         fem_extra +
         "\n[[fem.prescribed_contact]]\ngroups = \"rake, edge\"\nconductance = 1e6\n"
         "workpiece_temperature = 900.0\n"
         "[[fem.probe]]\nname = \"rake_50um\"\nposition = [-1e-6, 50e-6]\n" +
         tail;
}

std::string write_scene(const std::string& name, const std::string& text) {
  const fs::path file = scratch() / name;
  std::ofstream(file) << text;
  return file.string();
}

bool have_gmsh() { return std::system("gmsh --version > /dev/null 2>&1") == 0; }

}  // namespace

TEST(FemSolverCli, BadScenesExitWithCode2) {
  const ProcessResult missing = run("--scene /nonexistent/scene.toml");
  EXPECT_EQ(missing.code, 2) << missing.output;

  const ProcessResult no_scene = run("--out /tmp");
  EXPECT_EQ(no_scene.code, 2) << no_scene.output;

  const ProcessResult unknown =
      run("--scene " + write_scene("unknown.toml", scene("time_step = 1e-7\nspeed = 3")));
  EXPECT_EQ(unknown.code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("speed"), std::string::npos) << unknown.output;

  const ProcessResult negative =
      run("--scene " + write_scene("negative.toml", scene("time_step = -1e-7")));
  EXPECT_EQ(negative.code, 2) << negative.output;
  EXPECT_NE(negative.output.find("time_step"), std::string::npos) << negative.output;

  const ProcessResult bad_choice =
      run("--scene " + write_scene("choice.toml", scene("time_step = 1e-7\nscheme = \"rk4\"")));
  EXPECT_EQ(bad_choice.code, 2) << bad_choice.output;

  // More steps than fem.max_steps to fem.end_time: refused at the door, naming both.
  const ProcessResult endless =
      run("--check --scene " +
          write_scene("endless.toml", scene("time_step = 1e-10\nmax_steps = 1000")));
  EXPECT_EQ(endless.code, 2) << endless.output;
  EXPECT_NE(endless.output.find("makes 200,000 steps to fem.end_time = 20.00 us, more than "
                                "fem.max_steps = 1,000"),
            std::string::npos)
      << endless.output;

  // A tool step that makes the scene's windows (coupling.window_steps x sph.time.max_dt = 10 x
  // 500 ns = 5 us) too many steps or no whole number of them: refused at the door, not at the
  // first window.
  const std::string windows =
      "[coupling]\nwindow_steps = 10\n[sph.time]\nmax_dt = 5e-7\nend = 1e-4\n";
  const ProcessResult tiny =
      run("--check --scene " + write_scene("tiny_step.toml", scene("time_step = 1e-11") + windows));
  EXPECT_EQ(tiny.code, 2) << tiny.output;
  EXPECT_NE(tiny.output.find("fem.time_step: 10.00 ps makes 500,000 steps in the scene's window "
                             "of 5.000 us (coupling.window_steps x sph.time.max_dt = 10 x 500.0 "
                             "ns), more than fem.max_steps_per_window = 100,000"),
            std::string::npos)
      << tiny.output;
  const ProcessResult uneven = run(
      "--check --scene " + write_scene("uneven_step.toml", scene("time_step = 3e-7") + windows));
  EXPECT_EQ(uneven.code, 2) << uneven.output;
  EXPECT_NE(uneven.output.find("does not divide the scene's window of 5.000 us"), std::string::npos)
      << uneven.output;
}

TEST(FemSolverCli, ExplicitAboveTheBoundExitsWithCode2AndTheBound) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  const ProcessResult r = run("--scene " + write_scene("unstable.toml", scene("time_step = 1e-5")));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("stability bound"), std::string::npos) << r.output;
}

// The door's bound takes the contact groups in full contact at the workpiece's hc, so --check
// refuses a step that a window with contact would make unstable, naming that bound, and a step
// below it passes; the stiffer contact gives the smaller bound.
TEST(FemSolverCli, CheckRefusesAnExplicitStepAboveTheFullContactBound) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  auto bound_in = [](const std::string& output) {  // [s] from "stability bound 22.71 ns"
    const auto at = output.find("stability bound ");
    if (at == std::string::npos) return -1.0;
    std::istringstream text(output.substr(at + 16));
    double value = 0;
    std::string unit;
    text >> value >> unit;
    const double scale = unit == "ns" ? 1e-9 : unit == "us" ? 1e-6 : unit == "ms" ? 1e-3 : 1.0;
    return value * scale;
  };
  auto check = [&](const std::string& dt, const std::string& hc) {
    return run("--check --scene " +
               write_scene("explicit_" + hc + ".toml",
                           scene("time_step = " + dt, "[contact]\nconductance = " + hc + "\n")));
  };
  const ProcessResult soft = check("1e-5", "1e6"), stiff = check("1e-5", "1e8");
  EXPECT_EQ(soft.code, 2) << soft.output;
  EXPECT_EQ(stiff.code, 2) << stiff.output;
  EXPECT_NE(stiff.output.find("full contact at contact.conductance = 100.0e6 W/(m2 K)"),
            std::string::npos)
      << stiff.output;
  const double soft_bound = bound_in(soft.output), stiff_bound = bound_in(stiff.output);
  EXPECT_GT(stiff_bound, 0);
  EXPECT_LT(stiff_bound, soft_bound) << soft.output << stiff.output;
  // Just below the stiff bound: valid.
  char below[32];
  std::snprintf(below, sizeof below, "%.6g", 0.99 * stiff_bound);
  const ProcessResult fine = check(below, "1e8");
  EXPECT_EQ(fine.code, 0) << fine.output;
}

TEST(FemSolverCli, MissingGroupExitsWithCode2) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  const std::string text = scene("time_step = 1e-7\n[fem.boundary]\ndirichlet = \"top, bottom\"");
  const ProcessResult r = run("--scene " + write_scene("group.toml", text));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("'bottom'"), std::string::npos) << r.output;
}

TEST(FemSolverCli, StandaloneRunWritesTheOutputs) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  const fs::path out = scratch() / "out";
  const ProcessResult r =
      run("--scene " +
          write_scene("good.toml", scene("scheme = \"backward_euler\"\ntime_step = 1e-6")) +
          " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* file :
       {"summary.json", "probes.csv", "energy.csv", "tool.pvd", "tool_00000.vtu"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  std::ifstream summary_file(out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary["steps"], 20);
  EXPECT_EQ(summary["scheme"], "backward_euler");
  EXPECT_GT(summary["peak_tool_temperature_K"].get<double>(), 300.0);
  std::ifstream probes(out / "probes.csv");
  std::string header;
  std::getline(probes, header);
  EXPECT_EQ(header, "time [s],rake_50um [K],peak_tool_temperature [K]");
}

TEST(FemSolverCli, ShippedScenesAreValid) {
  // The standalone scene runs (shortened); the partner scene reads without error.
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  const fs::path out = scratch() / "ibvp";
  const ProcessResult r =
      run("--scene " + cosim::testing::source_dir(COSIM_SOURCE_DIR) +
          "/launch/scenes/fem_ibvp.toml --set fem.end_time=1e-6 --out " + out.string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  const cosim::Scene partner = cosim::Scene::from_file(
      cosim::testing::source_dir(COSIM_SOURCE_DIR) + "/launch/scenes/fem_partner.toml");
  const cosim::fem::FemConfig config = cosim::fem::read_fem_config(partner);
  EXPECT_EQ(config.time.scheme, cosim::fem::TimeScheme::backward_euler);
}

namespace {
// The last row of a run's probes.csv, as numbers.
std::vector<double> last_probe_row(const fs::path& out) {
  std::ifstream probes(out / "probes.csv");
  std::string line, last;
  while (std::getline(probes, line))
    if (!line.empty()) last = line;
  std::vector<double> values;
  std::stringstream row(last);
  for (std::string cell; std::getline(row, cell, ',');) values.push_back(std::stod(cell));
  return values;
}
}  // namespace

// fem.solver = "dense": the run names its solver in summary.json and ends where the sparse
// Cholesky run of the same scene ends (probes to 1e-10 K relative); a memory limit below its
// operator exits with code 2 naming the limit.
TEST(FemSolverCli, DenseSolverRunMatchesTheDirectRunAndNamesItself) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  std::vector<double> rows[2];
  const char* solvers[2] = {"direct", "dense"};
  for (int k = 0; k < 2; ++k) {
    const fs::path out = scratch() / (std::string("out_") + solvers[k]);
    const std::string text = scene("scheme = \"backward_euler\"\ntime_step = 1e-6\nsolver = \"" +
                                   std::string(solvers[k]) + "\"");
    const ProcessResult r = run("--scene " + write_scene(std::string(solvers[k]) + ".toml", text) +
                                " --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    std::ifstream summary_file(out / "summary.json");
    const auto summary = nlohmann::json::parse(summary_file);
    EXPECT_EQ(summary["solver"], solvers[k]);
    rows[k] = last_probe_row(out);
  }
  ASSERT_EQ(rows[0].size(), 3u);
  ASSERT_EQ(rows[1].size(), 3u);
  EXPECT_EQ(rows[1][0], rows[0][0]) << "the same end time";
  for (int c = 1; c < 3; ++c) EXPECT_NEAR(rows[1][c], rows[0][c], 1e-10 * rows[0][c]) << c;
  const ProcessResult refused =
      run("--scene " +
          write_scene("dense_limit.toml", scene("scheme = \"backward_euler\"\ntime_step = 1e-6\n"
                                                "solver = \"dense\"\ndense_memory_limit = 1000")));
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find("dense_memory_limit"), std::string::npos) << refused.output;
}
