// Failure handling: a non-finite value or a particle leaving the domain stops the run with a
// NumericalError naming the step, the particle and the field, the state set back to the last
// good step; removal mode counts the particles instead; bad scenes are InputErrors.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

std::string block(const std::string& extra_domain, const std::string& velocity) {
  return "name = \"block\"\n[sph]\ndx = 1e-3\n[sph.time]\nend = 1\ncheck_interval = 4\n"
         "[sph.domain]\nmin = [-0.02, -0.02]\nmax = [0.02, 0.02]\n" +
         extra_domain +
         "[sph.material]\ndensity = 1000\nyoungs_modulus = 1e6\npoisson_ratio = 0.3\n"
         "[sph.mechanics]\n[[sph.body]]\nshape = \"rectangle\"\nmin = [0, 0]\nmax = [0.01, 0.01]\n"
         "velocity = " +
         velocity + "\n";
}

TEST(Failures, NonFiniteForceNamesStepParticleAndFieldAndKeepsTheLastGoodState) {
  Solver<double> solver(testing::config_from(block("", "[0, 0]")), Backend::cpu());
  solver.step();
  const double dt = solver.dt();
  const double inject_after = solver.time() + 5.5 * dt;  // the 7th step
  // A hook must depend on time and state only: the solver replays steps to find the failure.
  solver.set_external_load_hook([&](const ParticleView<double>& view,
                                    const ExternalLoads<double>& loads, double time, double) {
    for (std::size_t i = 0; i < view.count; ++i)
      if (time > inject_after && view.id[i] == 17)
        loads.force_x[i] = std::numeric_limits<double>::quiet_NaN();
  });
  try {
    for (int k = 0; k < 20; ++k) solver.step();
    FAIL() << "no NumericalError";
  } catch (const NumericalError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("step 7 "), std::string::npos) << message;
    EXPECT_NE(message.find("particle id 17 "), std::string::npos) << message;
    EXPECT_NE(message.find("velocity or acceleration is not finite"), std::string::npos) << message;
    EXPECT_EQ(error.exit_code(), 4);
  }
  EXPECT_EQ(solver.step_count(), 6);
  const HostParticles p = solver.to_host();
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_TRUE(std::isfinite(p.vx[i]));
}

TEST(Failures, AParticleMovingMoreThanHInOneStepIsNamed) {
  const Config config = testing::config_from(block("", "[0, 0]"));
  Solver<double> solver(config, Backend::cpu());
  solver.step();
  const double kick_after = solver.time() + 2.5 * solver.dt();  // in the 4th step
  const double h = config.smoothing_length();
  solver.set_external_load_hook([&](const ParticleView<double>& view,
                                    const ExternalLoads<double>& loads, double time, double dt) {
    for (std::size_t i = 0; i < view.count; ++i)  // dv = 3 h / dt: the next step moves 3 h
      if (time > kick_after && time < kick_after + dt && view.id[i] == 60)
        loads.force_x[i] = view.mass[i] * 3 * h / (dt * dt);
  });
  try {
    for (int k = 0; k < 20; ++k) solver.step();
    FAIL() << "no NumericalError";
  } catch (const NumericalError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("step 5 "), std::string::npos) << message;
    EXPECT_NE(message.find("particle id 60 "), std::string::npos) << message;
    EXPECT_NE(message.find("moved more than the smoothing length"), std::string::npos) << message;
  }
  EXPECT_EQ(solver.step_count(), 4);
}

// The near lists (numerics.near_lists) hold only pairs within 2h + margin; the solver refreshes
// them on a speed bound taken at the checks. A particle pushed from rest between checks outruns
// that bound: loop A raises the fallback flag and the loops walk the full Verlet list until the
// next check refreshes the near lists, so no pair is lost: the run equals the full-list run
// (bitwise on the CPU, one lane: the same pairs in the same order). The push moves particle 17
// by 0.021 n (n - 1) dx in n steps: past the guard (margin / 2 = 0.05 dx) in step 3, and in
// step 4 past 0.172 dx, where its lattice neighbour at (3, 1) dx comes inside the support
// 2h = 3 dx (3.16 dx at the refresh: not in its near list), before the first check (after step
// 4, check_interval = 4) and under half the skin (0.5 dx) through step 5.
TEST(Failures, OutrunningTheNearListsFallsBackToTheFullList) {
  auto run = [](bool near_lists, SolverStatistics* statistics) {
    Config config = testing::config_from(block("", "[0, 0]"));
    config.numerics.near_lists = near_lists;
    config.numerics.skin_over_dx = 1.0;
    config.numerics.near_margin_over_skin = 0.1;  // margin 0.1 dx
    Solver<double> solver(config, Backend::cpu());
    const double dt = solver.dt(), dx = 1e-3;
    solver.set_external_load_hook(
        [&](const ParticleView<double>& view, const ExternalLoads<double>& loads, double, double) {
          for (std::size_t i = 0; i < view.count; ++i)
            if (view.id[i] == 17) loads.force_x[i] = view.mass[i] * 0.042 * dx / (dt * dt);
        });
    for (int k = 0; k < 5; ++k) solver.step();
    if (statistics) *statistics = solver.statistics();
    return solver.to_host();
  };
  SolverStatistics near_statistics;
  const HostParticles full = run(false, nullptr), near = run(true, &near_statistics);
  EXPECT_GE(near_statistics.near_fallbacks, 1);
  ASSERT_EQ(near.size(), full.size());
  for (std::size_t i = 0; i < full.size(); ++i) {
    ASSERT_EQ(near.id[i], full.id[i]) << i;
    EXPECT_EQ(near.x[i], full.x[i]) << "particle id " << full.id[i];
    EXPECT_EQ(near.y[i], full.y[i]) << "particle id " << full.id[i];
    EXPECT_EQ(near.vx[i], full.vx[i]) << "particle id " << full.id[i];
    EXPECT_EQ(near.vy[i], full.vy[i]) << "particle id " << full.id[i];
  }
}

TEST(Failures, LeavingTheDomainIsAnErrorWithIdAndPosition) {
  Solver<double> solver(testing::config_from(block("", "[0, 300]")), Backend::cpu());
  try {
    solver.advance_to(1e-4);
    FAIL() << "no NumericalError";
  } catch (const NumericalError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("left the domain"), std::string::npos) << message;
    EXPECT_NE(message.find("particle id "), std::string::npos) << message;
  }
  const HostParticles p = solver.to_host();
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_LE(p.y[i], 0.02);
}

TEST(Failures, LeavingParticlesAreRemovedAndCountedWhereTheSceneSaysSo) {
  Solver<double> solver(testing::config_from(block("on_leaving = \"remove\"\n", "[0, 300]")),
                        Backend::cpu());
  const std::size_t before = solver.particle_count();
  solver.advance_to(1e-4);  // the block (11 x 11) moves 30 mm: all of it leaves at y = 20 mm
  EXPECT_LT(solver.particle_count(), before);
  EXPECT_EQ(solver.particle_count() + solver.statistics().removed_particles, before);
}

TEST(PartnerArrays, FollowTheirParticlesThroughNeighbourBuilds) {
  // A partner array holding each particle's id must still match the ids after many builds.
  Solver<double> solver(testing::config_from(block("", "[0, 30]")), Backend::cpu());
  const std::size_t index = solver.add_particle_array();
  {
    const ParticleView<double> view = solver.view();
    double* values = solver.particle_array(index);
    for (std::size_t i = 0; i < view.count; ++i) values[i] = double(view.id[i]);
  }
  solver.set_external_load_hook(
      [&](const ParticleView<double>& view, const ExternalLoads<double>&, double, double) {
        const double* values = solver.particle_array(index);
        for (std::size_t i = 0; i < view.count; ++i) ASSERT_EQ(values[i], double(view.id[i]));
      });
  solver.advance_to(2e-4);
  EXPECT_GT(solver.statistics().neighbour_builds, 5);
  const HostParticles p = solver.to_host();
  const double* values = solver.particle_array(index);
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(values[i], double(p.id[i]));
}

TEST(Failures, BadScenesAreInputErrorsNamingTheKey) {
  const std::string base = block("", "[0, 0]");
  std::string no_mechanics = base;
  no_mechanics.erase(no_mechanics.find("[sph.mechanics]\n"), 16);
  EXPECT_THROW(testing::config_from(no_mechanics + "[sph.plasticity]\n"), InputError);
  EXPECT_NO_THROW(testing::config_from(base + "[sph.plasticity]\n"));
  try {
    std::string text = base;
    text.replace(text.find("poisson_ratio = 0.3"), 19, "poisson_ratio = 0.5");
    testing::config_from(text);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("poisson_ratio"), std::string::npos) << error.what();
  }
  EXPECT_THROW(testing::config_from(base + "[sph.xsph]\nepsilon = 0.5\nunknown = 1\n"), InputError);
}

// A body that reaches outside [sph.domain] is refused at the door naming the body's key and the
// domain's extent (it failed at step 0); one that touches the domain's edge is fine.
TEST(Failures, ABodyOutsideTheDomainIsRefusedAtTheDoor) {
  const std::string inside = block("", "[0, 0]");  // the body [0, 0.01]^2 in [-0.02, 0.02]^2
  EXPECT_NO_THROW(testing::config_from(inside));
  std::string edge = inside;
  edge.replace(edge.find("max = [0.01, 0.01]"), 18, "max = [0.02, 0.01]");
  EXPECT_NO_THROW(testing::config_from(edge));
  std::string outside = inside;
  outside.replace(outside.find("max = [0.01, 0.01]"), 18, "max = [0.01, 0.03]");
  try {
    testing::config_from(outside);
    FAIL() << "a body outside the domain was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("sph.body[0].max: the body reaches y = 30.00 mm, outside sph.domain "
                        "(-20.00 mm .. 20.00 mm)"),
              std::string::npos)
        << error.what();
  }
}

// A scene whose bodies hold more particles than sph.max_particles is refused at the door, naming
// dx and the count, before any particle is made; the count is the one the solver makes.
TEST(Failures, TooManyParticlesAreRefusedAtTheDoor) {
  const std::string base = block("", "[0, 0]");  // 11 x 11 particles
  const Config config = testing::config_from(base);
  EXPECT_EQ(body_particle_count(config), double(initial_particles(config).size()));
  auto with_limit = [&](int limit) {
    std::string text = base;
    text.replace(text.find("dx = 1e-3\n"), 10,
                 "dx = 1e-3\nmax_particles = " + std::to_string(limit) + "\n");
    return text;
  };
  EXPECT_NO_THROW(testing::config_from(with_limit(121)));
  try {
    testing::config_from(with_limit(120));
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("sph.dx: 1.000 mm makes 121 particles of the bodies, "
                        "more than sph.max_particles = 120"),
              std::string::npos)
        << error.what();
  }
}

// A run to sph.time.end that needs more than sph.time.max_steps steps of the largest stable step
// (the one the solver takes at rest) is refused at the door, naming sph.time.end.
TEST(Failures, ARunLongerThanMaxStepsIsRefusedAtTheDoor) {
  const std::string base = block("", "[0, 0]");  // end = 1 s, at rest
  const double dt = Solver<double>(testing::config_from(base), Backend::cpu()).dt();
  const double steps = 1.0 / dt;
  auto refused_with = [&](double max_steps) {
    std::string text = base;
    text.replace(text.find("end = 1\n"), 8,
                 "end = 1\nmax_steps = " + std::to_string(std::int64_t(max_steps)) + "\n");
    const Scene scene = Scene::from_string(text, "test scene");
    try {
      check_run_length(read_config(scene.root()), scene.root());
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("sph.time.end: 1.000 s takes at least"),
                std::string::npos)
          << error.what();
      return true;
    }
    return false;
  };
  EXPECT_TRUE(refused_with(std::floor(steps) - 1)) << steps << " steps";
  EXPECT_FALSE(refused_with(std::ceil(steps) + 1)) << steps << " steps";
}

}  // namespace
}  // namespace cosim::sph
