// The same full thermo-mechanical scene on the CPU and the GPU (double: 1e-10 relative after
// 100 steps; float: recorded), and float against double on the CPU.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "backend_params.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

// A Ti6Al4V block sheared and compressed fast enough to yield within 100 steps, with every term
// on: plasticity, plastic heat, conduction, viscosity, artificial stress, XSPH; the bottom rows
// fixed at 300 K, the top rows driven.
const char* scene_text = R"(name = "all terms"
[sph]
dx = 1e-5
[sph.time]
end = 1.0
check_interval = 10
[sph.domain]
min = [-1e-4, -1e-4]
max = [4e-4, 4e-4]
[sph.material]
[sph.mechanics]
body_force = [0, -9.81]
[sph.plasticity]
taylor_quinney = 0.9
[sph.heat_conduction]
[sph.artificial_viscosity]
[sph.artificial_stress]
[sph.xsph]
[[sph.body]]
shape = "rectangle"
min = [0, 0]
max = [2.4e-4, 2.4e-4]
velocity_gradient = [2e5, 4e5, 0, -2e5]
temperature = 350
[[sph.boundary]]
velocity_kind = "fixed"
temperature = 300
[sph.boundary.region]
min = [-1, -1]
max = [1, 2.5e-5]
[[sph.boundary]]
velocity_kind = "prescribed"
velocity = [40, -20]
[sph.boundary.region]
min = [-1, 2.15e-4]
max = [1, 1]
)";

// The largest difference of each field over the particles (matched by id), relative to the
// field's largest magnitude.
double largest_relative_difference(const HostParticles& a, const HostParticles& b) {
  EXPECT_EQ(a.size(), b.size());
  std::vector<std::size_t> where(a.size());
  for (std::size_t i = 0; i < b.size(); ++i) where[b.id[i]] = i;
  double worst = 0;
  auto compare = [&](const std::vector<double>& fa, const std::vector<double>& fb,
                     const char* name) {
    double scale = 0, difference = 0;
    for (std::size_t i = 0; i < fa.size(); ++i) {
      scale = std::max(scale, std::abs(fa[i]));
      difference = std::max(difference, std::abs(fa[i] - fb[where[a.id[i]]]));
    }
    const double relative = scale > 0 ? difference / scale : difference;
    std::printf("  %-15s relative difference %.3e\n", name, relative);
    worst = std::max(worst, relative);
  };
  compare(a.x, b.x, "x");
  compare(a.vx, b.vx, "vx");
  compare(a.vy, b.vy, "vy");
  compare(a.density, b.density, "density");
  compare(a.sxx, b.sxx, "Sxx");
  compare(a.sxy, b.sxy, "Sxy");
  compare(a.plastic_strain, b.plastic_strain, "plastic_strain");
  compare(a.temperature, b.temperature, "temperature");
  return worst;
}

template <class Real>
HostParticles run_100_steps(const Backend& backend, const std::string& variant = "reference",
                            bool near_lists = true, SolverStatistics* statistics = nullptr) {
  Config config = testing::config_from(scene_text);
  config.numerics.loop_variant = variant;
  config.numerics.near_lists = near_lists;
  Solver<Real> solver(config, backend);
  for (int k = 0; k < 100; ++k) solver.step();
  if (statistics) *statistics = solver.statistics();
  const HostParticles p = solver.to_host();
  double plastic = 0;
  for (double e : p.plastic_strain) plastic = std::max(plastic, e);
  EXPECT_GT(plastic, 0.0) << "the scene should yield within 100 steps";
  return p;
}

class CpuAndGpu : public cosim::testing::OnEachBackend {};

TEST_P(CpuAndGpu, AgreeAfter100Steps) {
  COSIM_SKIP_WITHOUT_GPU();
  if (GetParam() == BackendKind::cpu) GTEST_SKIP() << "the CUDA instance compares with the CPU";
  const Backend gpu = backend();
  std::printf("double, CPU vs %s:\n", gpu.description().c_str());
  const double d = largest_relative_difference(run_100_steps<double>(Backend::cpu()),
                                               run_100_steps<double>(gpu));
  EXPECT_LT(d, 1e-10);
  std::printf("float, CPU vs GPU:\n");
  const double f =
      largest_relative_difference(run_100_steps<float>(Backend::cpu()), run_100_steps<float>(gpu));
  std::printf("recorded: double %.3e, float %.3e (largest relative field difference)\n", d, f);
  EXPECT_LT(f, 1e-3);
}

// Both compiled loop variants, on the near lists and on the whole Verlet list, on the GPU
// against the CPU's reference loops on the whole list (double: 1e-10).
TEST_P(CpuAndGpu, LoopVariantsAgreeWithTheCpuReference) {
  COSIM_SKIP_WITHOUT_GPU();
  if (GetParam() == BackendKind::cpu) GTEST_SKIP() << "the CUDA instance compares with the CPU";
  const HostParticles reference = run_100_steps<double>(Backend::cpu(), "reference", false);
  for (const std::string& variant : compiled_loop_variants())
    for (const bool near_lists : {true, false}) {
      std::printf("double, CPU reference vs GPU %s%s:\n", variant.c_str(),
                  near_lists ? "" : " (whole list)");
      EXPECT_LT(largest_relative_difference(
                    reference, run_100_steps<double>(backend(), variant, near_lists)),
                1e-10)
          << variant << (near_lists ? "" : " (whole list)");
    }
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(CpuAndGpu);

// The loop variants on the CPU (the same lambdas the GPU runs, one lane per particle): the near
// lists keep every sum's terms and order, so they give bitwise the whole list's state, in each
// variant; the lean loops' load order does not change a sum, their arithmetic does (round-off
// against the reference). The scene moves at 40 m/s, so the near lists are refreshed between
// builds (asserted).
TEST(LoopVariants, SameSumsOnTheCpu) {
  const Backend cpu = Backend::cpu();
  for (const std::string& variant : compiled_loop_variants()) {
    std::printf("double, %s: near lists vs the whole list on the CPU:\n", variant.c_str());
    SolverStatistics statistics;
    const HostParticles whole = run_100_steps<double>(cpu, variant, false);
    EXPECT_EQ(largest_relative_difference(
                  whole, run_100_steps<double>(cpu, variant, true, &statistics)),
              0.0)
        << variant;
    std::printf("  near lists: %zu of %zu pairs, %lld refreshes in %lld builds\n",
                statistics.near_pairs, statistics.neighbour_pairs,
                static_cast<long long>(statistics.near_refreshes),
                static_cast<long long>(statistics.neighbour_builds));
    EXPECT_GT(statistics.near_refreshes, statistics.neighbour_builds) << variant;
    EXPECT_LT(statistics.near_pairs, statistics.neighbour_pairs) << variant;
  }
  std::printf("double, reference vs lean on the CPU:\n");
  const double d = largest_relative_difference(run_100_steps<double>(cpu, "reference"),
                                               run_100_steps<double>(cpu, "lean"));
  std::printf("recorded: lean vs reference %.3e\n", d);
  EXPECT_GT(d, 0.0) << "lean changes the arithmetic: a zero means it did not run";
  EXPECT_LT(d, 1e-10);
}

TEST(LoopVariants, EveryListedVariantIsCompiledAndTheOthersAreInputErrors) {
  Config config = testing::config_from(scene_text);
  for (const std::string& variant : compiled_loop_variants()) {
    config.numerics.loop_variant = variant;
    EXPECT_NO_THROW(Solver<float>(config, Backend::cpu())) << variant;
  }
  for (const char* variant : {"lean+turbo", "baseline", "", "lean+near", "prefetch"}) {
    config.numerics.loop_variant = variant;
    try {
      Solver<double> solver(config, Backend::cpu());
      ADD_FAILURE() << "no InputError for '" << variant << "'";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("lean (the default) or reference"),
                std::string::npos)
          << error.what();
    }
  }
}

TEST(Precision, FloatFollowsDoubleOnTheCpu) {
  std::printf("float vs double on the CPU:\n");
  const double d = largest_relative_difference(run_100_steps<double>(Backend::cpu()),
                                               run_100_steps<float>(Backend::cpu()));
  std::printf("recorded: float vs double %.3e\n", d);
  EXPECT_LT(d, 1e-3);
}

}  // namespace
}  // namespace cosim::sph
