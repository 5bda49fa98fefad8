// Mechanical contact with the real SPH solver and the real contact library: an elastic Ti6Al4V
// block pressed against a flat rigid tool by a traction on its far side carries the load (the
// reaction equals it, the interior stress is the applied pressure); dragged along the tool it
// slides against mu N above the limit and sticks below it; the CUDA run agrees with the CPU run;
// the contact inside the position loop (the coupled run's) is the hook's contact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>
#include <vector>

#include "backend_params.hpp"
#include "cosim/core/errors.hpp"
#include "loop_contact.hpp"
#include "sph_block_on_tool.hpp"

namespace cosim::contact {
namespace {

using test::BlockOnTool;
using test::BlockOnToolSpec;
using test::BlockSample;

class SphContactMechanics : public testing::OnEachBackend {};

// Mean of a field over the samples with time in [from, to].
template <class F>
double mean_over(const std::vector<BlockSample>& samples, double from, double to, F field) {
  double sum = 0;
  int n = 0;
  for (const BlockSample& s : samples)
    if (s.time >= from && s.time <= to) {
      sum += field(s);
      ++n;
    }
  EXPECT_GT(n, 10);
  return sum / n;
}

// Settled under the load: the tool pushes back with the load (within 2%), and the stress in the
// block's middle rows is the applied pressure (uniaxial compression, equilibrium of a cut).
TEST_P(SphContactMechanics, BlockPressedAgainstAFlatToolCarriesTheLoad) {
  COSIM_SKIP_WITHOUT_GPU();
  BlockOnToolSpec spec;
  BlockOnTool block(backend(), spec);
  block.run_until(spec.drag_start);
  const BlockSample& last = block.samples().back();
  const double load = block.load();
  const double reaction = -last.reaction_y;
  std::printf(
      "SPH block pressed by a flat tool: load %.6e N/m, reaction %.6e N/m, "
      "error %.3e, block velocity (%.2e, %.2e) m/s after %zu steps\n",
      load, reaction, std::abs(reaction - load) / load, last.velocity_x, last.velocity_y,
      block.samples().size());
  EXPECT_NEAR(reaction, load, 0.02 * load);
  // Static: the reaction no longer changes over the last 10% of the settling time.
  const double late = mean_over(block.samples(), 0.9 * spec.drag_start, spec.drag_start,
                                [](const BlockSample& s) { return -s.reaction_y; });
  EXPECT_NEAR(late, load, 0.02 * load);
  // A still block: a speed far below what the load would give it in the settling time unopposed.
  const double unopposed = load / block.total_mass() * spec.drag_start;
  EXPECT_LT(std::hypot(last.velocity_x, last.velocity_y), 1e-6 * unopposed);
  // Interior stress: a horizontal cut through the block carries the load, so the mean sigma_yy
  // over a middle row (away from the loaded row and the contact row) is -pressure. (sigma_xx is
  // not zero there: the friction holds the top's Poisson expansion back.)
  const sph::HostParticles p = block.solver().to_host();
  for (int row = 3; row <= spec.rows - 4; ++row) {
    double syy = 0;
    int n = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (int(p.id[i]) / spec.columns == row) {
        syy += p.stress_yy(i);
        ++n;
      }
    syy /= n;
    std::printf("  row %d: mean sigma_yy %.5e Pa (applied %.5e)\n", row, syy, -spec.pressure);
    EXPECT_NEAR(syy, -spec.pressure, 0.03 * spec.pressure) << "row " << row;
  }
}

// Dragged by twice the friction limit: every contact particle slips, the friction is mu N and
// the block accelerates at (F - mu N) / M.
TEST_P(SphContactMechanics, BlockDraggedAboveTheLimitSlidesAtMuN) {
  COSIM_SKIP_WITHOUT_GPU();
  BlockOnToolSpec spec;
  BlockOnTool probe(Backend::cpu(), spec);  // only for the load (no steps)
  spec.drag = 2 * spec.friction_coefficient * probe.load();
  BlockOnTool block(backend(), spec);
  const double end = spec.drag_start + spec.drag_ramp + 4e-7;
  block.run_until(end);
  const double mu_n = spec.friction_coefficient * block.load();
  const double from = spec.drag_start + spec.drag_ramp + 1e-7;
  const double friction =
      mean_over(block.samples(), from, end, [](const BlockSample& s) { return s.friction_x; });
  const double normal =
      mean_over(block.samples(), from, end, [](const BlockSample& s) { return -s.normal_y; });
  // The block's acceleration over the same time, from its mean velocity.
  const BlockSample* first = nullptr;
  for (const BlockSample& s : block.samples())
    if (!first && s.time >= from) first = &s;
  const BlockSample& last = block.samples().back();
  const double acceleration = (last.velocity_x - first->velocity_x) / (last.time - first->time);
  const double expected = (spec.drag - mu_n) / block.total_mass();
  std::printf(
      "SPH block dragged at 2 mu N: friction %.5e N/m (mu N %.5e, mu x normal %.5e), "
      "acceleration %.5e m/s2 (expected %.5e), slid %.3e m\n",
      -friction, mu_n, spec.friction_coefficient * normal, acceleration, expected,
      0.5 * expected * (end - spec.drag_start) * (end - spec.drag_start));
  EXPECT_NEAR(-friction, mu_n, 0.02 * mu_n);
  EXPECT_NEAR(-friction, spec.friction_coefficient * normal, 0.02 * mu_n);
  EXPECT_NEAR(acceleration, expected, 0.02 * expected);
}

// Dragged by half the limit: the block sticks (it moves only by the contact's elastic give),
// and the friction balances the drag.
TEST_P(SphContactMechanics, BlockDraggedBelowTheLimitSticks) {
  COSIM_SKIP_WITHOUT_GPU();
  BlockOnToolSpec spec;
  BlockOnTool probe(Backend::cpu(), spec);
  spec.drag = 0.5 * spec.friction_coefficient * probe.load();
  BlockOnTool block(backend(), spec);
  const double end = spec.drag_start + spec.drag_ramp + 4e-7;
  block.run_until(end);
  const double from = spec.drag_start + spec.drag_ramp + 1e-7;
  const double friction =
      mean_over(block.samples(), from, end, [](const BlockSample& s) { return s.friction_x; });
  // The block's displacement along x since the drag started, from its mean velocity.
  double displacement = 0, largest_speed = 0;
  for (std::size_t k = 1; k < block.samples().size(); ++k) {
    const BlockSample& s = block.samples()[k];
    if (s.time <= spec.drag_start) continue;
    displacement += s.velocity_x * (s.time - block.samples()[k - 1].time);
    largest_speed = std::max(largest_speed, std::abs(s.velocity_x));
  }
  // Were the friction mu N at most half the drag (a slip), the block would have gone at least
  // this far: (F - mu N) is then >= F / 2 over the hold.
  const double hold = end - spec.drag_start - spec.drag_ramp;
  const double slip_distance = 0.5 * (0.5 * spec.drag / block.total_mass()) * hold * hold;
  std::printf(
      "SPH block dragged at mu N / 2: friction %.5e N/m (drag %.5e), displacement "
      "%.3e m (a slip would give > %.3e m), largest speed %.3e m/s\n",
      -friction, spec.drag, displacement, slip_distance, largest_speed);
  EXPECT_NEAR(-friction, spec.drag, 0.02 * spec.drag);
  EXPECT_LT(std::abs(displacement), 1e-2 * slip_distance);
  EXPECT_LT(std::abs(displacement), 1e-2 * spec.dx);
}

// The slide (settling, then dragged at 2 mu N: contact, friction history through reorderings) on
// the backend under test against the CPU, in double, step by step.
TEST_P(SphContactMechanics, AgreesWithTheCpuRunInDouble) {
  COSIM_SKIP_WITHOUT_GPU();
  if (GetParam() == BackendKind::cpu) GTEST_SKIP() << "the CPU is the reference of this test";
  BlockOnToolSpec spec;
  BlockOnTool probe(Backend::cpu(), spec);
  spec.drag = 2 * spec.friction_coefficient * probe.load();
  const int steps = 2000;
  BlockOnTool cpu(Backend::cpu(), spec), gpu(backend(), spec);
  cpu.run_steps(steps);
  gpu.run_steps(steps);
  const double load = cpu.load();
  ASSERT_EQ(cpu.samples().size(), gpu.samples().size());
  double force_error = 0, velocity_error = 0;
  for (std::size_t k = 0; k < cpu.samples().size(); ++k) {
    const BlockSample &a = cpu.samples()[k], &b = gpu.samples()[k];
    force_error = std::max({force_error, std::abs(a.reaction_y - b.reaction_y),
                            std::abs(a.friction_x - b.friction_x)});
    velocity_error = std::max(velocity_error, std::abs(a.velocity_x - b.velocity_x));
  }
  const sph::HostParticles pa = cpu.solver().to_host(), pb = gpu.solver().to_host();
  ASSERT_EQ(pa.size(), pb.size());
  std::vector<double> xa(pa.size()), ya(pa.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    xa[pa.id[i]] = pa.x[i];
    ya[pa.id[i]] = pa.y[i];
  }
  double position_error = 0;
  for (std::size_t i = 0; i < pb.size(); ++i)
    position_error = std::max(
        {position_error, std::abs(pb.x[i] - xa[pb.id[i]]), std::abs(pb.y[i] - ya[pb.id[i]])});
  const double speed = std::abs(cpu.samples().back().velocity_x);
  std::printf(
      "CUDA vs CPU over %d steps: forces %.3e of the load, block velocity %.3e of "
      "%.3e m/s, positions %.3e dx\n",
      steps, force_error / load, velocity_error, speed, position_error / spec.dx);
  EXPECT_LT(force_error, 1e-9 * load);
  EXPECT_LT(velocity_error, 1e-9 * speed);
  EXPECT_LT(position_error, 1e-9 * spec.dx);
}

// The slide with the contact over its near list (the SPH solver's bound: its neighbour builds as
// epochs, half its skin as the displacement) against the same run over every particle: the same
// forces and block velocity every step (bitwise on the CPU), the same final positions; the list
// rebuilt at the solver's builds only, not at every step.
// Two runs of the same block that must agree step by step and particle by particle: to the bit
// (tolerance 0) or relatively; returns the largest |reaction| of run b.
double expect_same_runs(BlockOnTool& a, BlockOnTool& b, double tolerance) {
  const double load = a.load(), dx = a.spec().dx;
  EXPECT_EQ(a.samples().size(), b.samples().size());
  double largest_reaction = 0;
  for (std::size_t k = 0; k < std::min(a.samples().size(), b.samples().size()); ++k) {
    const BlockSample &sa = a.samples()[k], &sb = b.samples()[k];
    EXPECT_EQ(sa.time, sb.time) << "step " << k;
    EXPECT_NEAR(sa.reaction_y, sb.reaction_y, tolerance * load) << "step " << k;
    EXPECT_NEAR(sa.friction_x, sb.friction_x, tolerance * load) << "step " << k;
    EXPECT_NEAR(sa.velocity_x, sb.velocity_x, tolerance * std::abs(sa.velocity_x) + 1e-300)
        << "step " << k;
    if (::testing::Test::HasFailure()) return largest_reaction;  // one step's report is enough
    largest_reaction = std::max(largest_reaction, std::abs(sb.reaction_y));
  }
  const sph::HostParticles pa = a.solver().to_host(), pb = b.solver().to_host();
  EXPECT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < std::min(pa.size(), pb.size()); ++i) {
    EXPECT_EQ(pa.id[i], pb.id[i]);
    EXPECT_NEAR(pa.x[i], pb.x[i], tolerance * dx);
    EXPECT_NEAR(pa.y[i], pb.y[i], tolerance * dx);
    EXPECT_NEAR(pa.vx[i], pb.vx[i], tolerance * std::abs(pa.vx[i]) + 1e-300);
    if (::testing::Test::HasFailure()) break;
  }
  return largest_reaction;
}

// The block dragged at twice the friction limit soon after the start (it slides, so the solver
// rebuilds its neighbours), for comparing two ways of running the contact.
BlockOnToolSpec dragged_spec() {
  BlockOnToolSpec spec;
  BlockOnTool probe(Backend::cpu(), spec);
  spec.drag = 2 * spec.friction_coefficient * probe.load();
  spec.drag_start = 1e-7;
  spec.drag_ramp = 0.5e-7;
  return spec;
}

TEST_P(SphContactMechanics, NearListRunIsTheFullRun) {
  COSIM_SKIP_WITHOUT_GPU();
  BlockOnToolSpec spec = dragged_spec();
  const int steps = 1500;
  BlockOnTool full(backend(), spec);
  spec.near_list = true;
  BlockOnTool listed(backend(), spec);
  full.run_steps(steps);
  listed.run_steps(steps);
  expect_same_runs(full, listed, GetParam() == BackendKind::cpu ? 0.0 : 1e-12);
  // The slide moved the block, so the solver rebuilt its neighbours and the list followed.
  const std::int64_t sph_builds = listed.solver().statistics().neighbour_builds;
  const NearList& near = listed.contact().near_list();
  std::printf("%d steps: %lld SPH neighbour builds, %lld near-list builds, %zu listed of %zu\n",
              steps, static_cast<long long>(sph_builds), static_cast<long long>(near.builds()),
              near.size(), listed.solver().particle_count());
  EXPECT_GE(sph_builds, 2);
  EXPECT_EQ(near.steps(), steps);
  EXPECT_GE(near.builds(), sph_builds - 1);
  EXPECT_LT(near.builds(), steps / 10);
}

// The contact inside the solver's position loop (Solver::set_loop_contact, what the coupled run
// uses) against the hook that runs SolverContact::step over the near list after the loop: the
// same particles get the same forces from the same code, so on the CPU the runs agree to the bit;
// on the GPU to round-off (the contact's code is compiled into another kernel).
TEST_P(SphContactMechanics, LoopContactRunIsTheHookRun) {
  COSIM_SKIP_WITHOUT_GPU();
  BlockOnToolSpec spec = dragged_spec();
  spec.near_list = true;
  const int steps = 1200;
  BlockOnTool hooked(backend(), spec);
  spec.loop_contact = true;
  BlockOnTool in_loop(backend(), spec);
  hooked.run_steps(steps);
  in_loop.run_steps(steps);
  ASSERT_EQ(in_loop.samples().size(), std::size_t(steps));
  const double largest_reaction =
      expect_same_runs(hooked, in_loop, GetParam() == BackendKind::cpu ? 0.0 : 1e-12);
  // The tool carried the load (the contact ran in the loop, not nothing in both).
  EXPECT_GT(largest_reaction, 0.5 * hooked.load());
  EXPECT_EQ(in_loop.contact().near_list().steps(), steps);
  EXPECT_GE(in_loop.solver().statistics().neighbour_builds, 1);
}

// A small elastic block (the loop contact's refusals need a solver, not a run).
sph::Config small_block() {
  sph::Config c;
  c.dx = 5e-6;
  c.end_time = 1;
  c.modules.mechanics = c.modules.deviatoric_stress = true;
  sph::Body body;
  body.shape = "rectangle";
  body.min = {0, 0};
  body.max = {4 * c.dx, 4 * c.dx};
  c.bodies.push_back(body);
  c.domain.min = {-10 * c.dx, -10 * c.dx};
  c.domain.max = {10 * c.dx, 10 * c.dx};
  return c;
}

template <class Real>
typename sph::Solver<Real>::LoopContactHook no_contact() {
  typename sph::Solver<Real>::LoopContactHook h;
  if constexpr (std::is_same_v<Real, double>)
    h = sph::coupled::loop_contact_hook([](const sph::ParticleView<double>&,
                                           const sph::ExternalLoads<double>&, double,
                                           double) { return LoopContact{}; });
  else
    h.plan = [](const sph::ParticleView<Real>&, const sph::ExternalLoads<Real>&, double, double) {
      return sph::LoopContactStep{};
    };
  h.finish = [] {};
  return h;
}

// Float solvers keep the hook; a loop contact and a hook are one or the other.
TEST(SphLoopContact, IsRefusedByAFloatSolverAndBesideAHook) {
  sph::Solver<float> single(small_block(), Backend::cpu());
  EXPECT_THROW(single.set_loop_contact(no_contact<float>()), InputError);
  sph::Solver<double> solver(small_block(), Backend::cpu());
  solver.set_external_load_hook(
      [](const sph::ParticleView<double>&, const sph::ExternalLoads<double>&, double, double) {});
  EXPECT_THROW(solver.set_loop_contact(no_contact<double>()), InputError);
  solver.set_external_load_hook({});
  solver.set_loop_contact(no_contact<double>());
  EXPECT_THROW(
      solver.set_external_load_hook([](const sph::ParticleView<double>&,
                                       const sph::ExternalLoads<double>&, double, double) {}),
      InputError);
  sph::Solver<double>::LoopContactHook half = no_contact<double>();
  half.finish = nullptr;
  EXPECT_THROW(solver.set_loop_contact(half), InternalError);
  sph::Solver<double>::LoopContactHook without_kernels = no_contact<double>();
  without_kernels.kernels = nullptr;  // a plan whose owner compiled no loops with its contact
  EXPECT_THROW(solver.set_loop_contact(without_kernels), InternalError);
  solver.step();  // a loop contact that finds nobody: the plain step
  EXPECT_EQ(solver.step_count(), 1);
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(SphContactMechanics);

}  // namespace
}  // namespace cosim::contact
