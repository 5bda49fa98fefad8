// The contact step over the near list against the step over every particle (the one-thread-per-
// particle pass the geometry and law tests verify): the same outputs, friction histories, loads
// and interface integrals, step after step, while particles enter and leave the grid between
// rebuilds and the arrays are reordered; and the list itself against the grid's own numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "contact_test_support.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/particle_arrays.hpp"
#include "cosim/contact/solver_particles.hpp"
#include "cosim/contact/tool_outline.hpp"

namespace cosim::contact {
namespace {

constexpr double dx = 2e-6, mass = 4430 * dx * dx, dt = 1e-9;

ContactParameters parameters() {
  ContactParameters p;
  p.penalty_stiffness = 0.02;
  p.friction_coefficient = 0.35;
  p.contact_conductance = 1e7;
  p.contact_length = dx;
  p.thermal_contact_distance = 0.5 * dx;
  return p;
}

// Tolerance of the list step against the full step: the same arithmetic on the CPU (serial
// below 4,096 particles, visiting the listed particles in the same ascending order, so even the
// atomics add in the same order); on the GPU the lanes' reductions give the same closest segment,
// and the atomics add in any order.
double tolerance(const Backend& b) { return b.is_cuda() ? 1e-12 : 0.0; }

void expect_same(const std::vector<double>& list, const std::vector<double>& full, double relative,
                 const std::string& what) {
  ASSERT_EQ(list.size(), full.size()) << what;
  double scale = 0;
  for (double v : full) scale = std::max(scale, std::abs(v));
  for (std::size_t i = 0; i < list.size(); ++i)
    ASSERT_NEAR(list[i], full[i], relative * scale) << what << " [" << i << "]";
}

void expect_same_points(const std::vector<ContactPoint>& list,
                        const std::vector<ContactPoint>& full, double relative,
                        const std::string& what) {
  ASSERT_EQ(list.size(), full.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    ASSERT_EQ(list[i].segment, full[i].segment) << what << " particle " << i;
    ASSERT_EQ(list[i].inside, full[i].inside) << what << " particle " << i;
    ASSERT_EQ(list[i].thermal_segment, full[i].thermal_segment) << what << " particle " << i;
    ASSERT_NEAR(list[i].distance, full[i].distance, relative * dx) << what << " particle " << i;
    ASSERT_NEAR(list[i].weight_b, full[i].weight_b, relative) << what << " particle " << i;
  }
}

// The interface integrals, term by term (each to its own scale).
void expect_same_terms(const std::vector<double>& a, const std::vector<double>& b,
                       double relative) {
  ASSERT_EQ(a.size(), b.size());
  const std::size_t s = a.size() / interface_term_count;
  for (std::size_t k = 0; k < interface_term_count; ++k)
    expect_same(std::vector<double>(a.begin() + k * s, a.begin() + (k + 1) * s),
                std::vector<double>(b.begin() + k * s, b.begin() + (k + 1) * s), relative,
                "interface term " + std::to_string(k));
}

// Two copies of the same particles: one stepped over every particle, one over the near list.
struct Pair {
  ContactParticleArrays full, list;
  DeviceArray<double> full_load_x, full_load_y, full_load_heat;
  DeviceArray<double> list_load_x, list_load_y, list_load_heat;
  InterfaceAccumulator full_accumulator, list_accumulator;

  Pair(const Backend& b, const std::vector<double>& x, const std::vector<double>& y,
       const std::vector<double>& vx, const std::vector<double>& vy, const std::vector<double>& t,
       std::size_t segments)
      : full(b, x, y, vx, vy, std::vector<double>(x.size(), mass), t),
        list(b, x, y, vx, vy, std::vector<double>(x.size(), mass), t),
        full_load_x(b, x.size()),
        full_load_y(b, x.size()),
        full_load_heat(b, x.size()),
        list_load_x(b, x.size()),
        list_load_y(b, x.size()),
        list_load_heat(b, x.size()),
        full_accumulator(b, segments),
        list_accumulator(b, segments) {}

  static ContactParticles with_loads(ContactParticleArrays& a, DeviceArray<double>& lx,
                                     DeviceArray<double>& ly, DeviceArray<double>& lh) {
    ContactParticles p = a.view();
    p.add_force_x = lx.data();
    p.add_force_y = ly.data();
    p.add_heat = lh.data();
    return p;
  }
  ContactParticles full_view() {
    return with_loads(full, full_load_x, full_load_y, full_load_heat);
  }
  ContactParticles list_view() {
    return with_loads(list, list_load_x, list_load_y, list_load_heat);
  }

  // Loads start every step from the same non-zero values, so "untouched" is checked too.
  void reset_loads(const std::vector<double>& start) {
    for (DeviceArray<double>* a :
         {&full_load_x, &full_load_y, &full_load_heat, &list_load_x, &list_load_y, &list_load_heat})
      a->copy_from_host(start);
  }

  void set_positions(const std::vector<double>& x, const std::vector<double>& y) {
    full.x.copy_from_host(x);
    full.y.copy_from_host(y);
    list.x.copy_from_host(x);
    list.y.copy_from_host(y);
  }

  void expect_same_state(double relative, const std::string& when) {
    expect_same_points(list.contact_points.to_host(), full.contact_points.to_host(), relative,
                       when);
    expect_same(list.contact_force_x.to_host(), full.contact_force_x.to_host(), relative,
                when + ": penalty x");
    expect_same(list.contact_force_y.to_host(), full.contact_force_y.to_host(), relative,
                when + ": penalty y");
    expect_same(list.friction_force_x.to_host(), full.friction_force_x.to_host(), relative,
                when + ": friction x");
    expect_same(list.friction_force_y.to_host(), full.friction_force_y.to_host(), relative,
                when + ": friction y");
    expect_same(list.contact_heat_rate.to_host(), full.contact_heat_rate.to_host(), relative,
                when + ": heat rate");
    expect_same(list_load_x.to_host(), full_load_x.to_host(), relative, when + ": load x");
    expect_same(list_load_y.to_host(), full_load_y.to_host(), relative, when + ": load y");
    expect_same(list_load_heat.to_host(), full_load_heat.to_host(), relative, when + ": load heat");
  }

  void expect_same_integrals(double relative) {
    expect_same_terms(list_accumulator.integrals(), full_accumulator.integrals(), relative);
  }
};

// Whether q (tool frame) is inside the tool or within `reach` [m] of its outline, from the
// outline itself: such a particle must be listed when reach is the grid's search radius.
bool within_reach(const coupling::InterfaceDefinition& tool, double qx, double qy, double reach) {
  return test::winding_number(tool, qx, qy) != 0 ||
         test::closest_point(tool, qx, qy).distance <= reach;
}

// A jittered lattice (columns i0..i1, rows j0..j1, spacing dx, each point moved by up to
// `jitter` dx) with random velocities and temperatures, the points `keep` accepts; and random
// temperatures for the tool's nodes.
struct Cloud {
  std::vector<double> x, y, vx, vy, t, node_temperature;
};

template <class Keep>
Cloud jittered_cloud(std::uint64_t seed, int i0, int i1, int j0, int j1, double jitter,
                     std::size_t tool_nodes, Keep keep) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> shift(-jitter, jitter), speed(-3, 3), hot(300, 1300);
  Cloud c;
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const double px = (i + shift(rng)) * dx, py = (j + shift(rng)) * dx;
      const double vx = speed(rng), vy = speed(rng), t = hot(rng);
      if (!keep(px, py)) continue;
      c.x.push_back(px);
      c.y.push_back(py);
      c.vx.push_back(vx);
      c.vy.push_back(vy);
      c.t.push_back(t);
    }
  c.node_temperature.resize(tool_nodes);
  for (double& value : c.node_temperature) value = hot(rng);
  return c;
}

Cloud jittered_cloud(std::uint64_t seed, int i0, int i1, int j0, int j1, double jitter,
                     std::size_t tool_nodes) {
  return jittered_cloud(seed, i0, i1, j0, j1, jitter, tool_nodes,
                        [](double, double) { return true; });
}

class NearListStep : public testing::OnEachBackend {};

// A lattice whose top the real tool cuts through at 0.07 dx per step, 1.5 dx deep: every
// particle oscillates about its own place with the declared bound as amplitude (each in its own
// direction and phase), and every 60 steps (out of step with the rebuilds) the arrays are reordered
// (the epoch changes), the friction histories permuted with them, the other outputs not (as
// SolverContact's). The list is rebuilt on the tool's travel and on the epochs; between rebuilds
// particles enter and leave the grid. Every step: all outputs equal to the full step's, and every
// particle in the grid listed.
TEST_P(NearListStep, ParticlesEnteringAndLeavingBetweenRebuildsGetTheFullStepsResults) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  ToolOutlineSpec spec;
  spec.rake_length = 30e-6;
  spec.clearance_length = 20e-6;
  spec.body_length = 20e-6;
  spec.segment_length = 1e-6;
  const auto tool = make_tool_outline(spec);
  const ContactModel model(b, tool, parameters());
  const SegmentGridView grid = model.grid().view();
  const double bound = 0.15 * dx;  // the SPH's half skin at its default 0.3 dx

  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1), speed(-3, 3), hot(300, 1300);
  std::vector<double> x0, y0, vx, vy, t, angle, phase;
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 60; ++i) {
      x0.push_back(i * dx);
      y0.push_back(j * dx);
      vx.push_back(speed(rng));
      vy.push_back(speed(rng));
      t.push_back(hot(rng));
      angle.push_back(2 * M_PI * unit(rng));
      phase.push_back(2 * M_PI * unit(rng));
    }
  const std::size_t n = x0.size();
  std::vector<double> node_temperature(tool.node_count());
  for (double& value : node_temperature) value = hot(rng);
  DeviceArray<double> tool_temperature(b, std::span<const double>(node_temperature));
  Pair pair(b, x0, y0, vx, vy, t, tool.segment_count());
  NearList near(b, grid.cell_size);

  // order[i]: which particle (of the lattice) sits at index i; the epoch counts reorderings.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  ParticleMotionBound motion{0, bound};
  ToolMotion tool_motion;
  tool_motion.velocity[0] = 0.07 * dx / dt;
  const int steps = 400;
  int entered_between_builds = 0, left_between_builds = 0, in_contact_steps = 0;
  std::vector<char> in_reach_at_build(n, 0), in_reach_before(n, 0);
  std::int64_t builds_seen = 0;
  const std::vector<double> load_start(n, 0.25);
  for (int step = 0; step < steps; ++step) {
    if (step % 60 == 37) {  // out of step with the rebuilds on the tool's travel
      // Reorder: positions follow from `order`; the histories are permuted with the particles.
      std::vector<std::size_t> permutation(n);
      std::iota(permutation.begin(), permutation.end(), std::size_t(0));
      std::shuffle(permutation.begin(), permutation.end(), rng);
      for (ContactParticleArrays* a : {&pair.full, &pair.list}) {
        const auto hx = a->friction_force_x.to_host(), hy = a->friction_force_y.to_host();
        std::vector<double> px(n), py(n);
        for (std::size_t i = 0; i < n; ++i) {
          px[i] = hx[permutation[i]];
          py[i] = hy[permutation[i]];
        }
        a->friction_force_x.copy_from_host(px);
        a->friction_force_y.copy_from_host(py);
      }
      std::vector<std::size_t> reordered(n);
      std::vector<double> rvx(n), rvy(n), rt(n);
      for (std::size_t i = 0; i < n; ++i) reordered[i] = order[permutation[i]];
      order = reordered;
      for (std::size_t i = 0; i < n; ++i) {
        rvx[i] = vx[order[i]];
        rvy[i] = vy[order[i]];
        rt[i] = t[order[i]];
      }
      for (ContactParticleArrays* a : {&pair.full, &pair.list}) {
        a->velocity_x.copy_from_host(rvx);
        a->velocity_y.copy_from_host(rvy);
        a->temperature.copy_from_host(rt);
      }
      motion.epoch += 1;
    }
    tool_motion.position[0] = 10 * dx + step * 0.07 * dx;
    tool_motion.position[1] = 27.5 * dx;
    std::vector<double> x(n), y(n);
    const double time = step * dt;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = order[i];
      const double s = std::sin(2 * M_PI * time / (37 * dt) + phase[k]);
      x[i] = x0[k] + 0.999 * bound * s * std::cos(angle[k]);
      y[i] = y0[k] + 0.999 * bound * s * std::sin(angle[k]);
    }
    pair.set_positions(x, y);
    pair.reset_loads(load_start);
    model.step(pair.full_view(), tool_motion, dt, tool_temperature.data(), &pair.full_accumulator);
    model.step(pair.list_view(), tool_motion, dt, tool_temperature.data(), &pair.list_accumulator,
               near, motion);
    pair.expect_same_state(tolerance(b), "step " + std::to_string(step));
    if (HasFatalFailure()) return;

    // Every particle inside the tool or within the search radius of it is listed.
    const std::vector<std::uint32_t> listed = near.indices_to_host();
    ASSERT_TRUE(std::is_sorted(listed.begin(), listed.end())) << "step " << step;
    const std::set<std::uint32_t> listed_set(listed.begin(), listed.end());
    ASSERT_EQ(listed_set.size(), listed.size()) << "a particle listed twice";
    std::vector<char> now(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = order[i];
      now[k] = within_reach(tool, x[i] - tool_motion.position[0], y[i] - tool_motion.position[1],
                            grid.search_radius);
      if (now[k]) {
        ASSERT_TRUE(listed_set.count(std::uint32_t(i))) << "step " << step << " i " << i;
      }
    }
    if (near.builds() != builds_seen) {
      builds_seen = near.builds();
      in_reach_at_build = now;
    } else {
      for (std::size_t k = 0; k < n; ++k) {
        entered_between_builds += now[k] && !in_reach_before[k] && !in_reach_at_build[k];
        left_between_builds += !now[k] && in_reach_before[k];
      }
    }
    in_reach_before = now;
    for (const ContactPoint& p : pair.full.contact_points.to_host())
      if (p.inside) {
        ++in_contact_steps;
        break;
      }
  }
  pair.expect_same_integrals(tolerance(b));
  // The scenario did what it is for: the list was reused, rebuilt on travel and on epochs, and
  // particles came within reach and left between rebuilds; the tool was pressed into the lattice.
  EXPECT_EQ(near.steps(), steps);
  EXPECT_LT(near.builds(), steps / 4);
  EXPECT_GT(near.builds(), steps / 60 + 1);
  EXPECT_GT(entered_between_builds, 10);
  EXPECT_GT(left_between_builds, 10);
  EXPECT_GT(in_contact_steps, steps / 2);
}

// The list at its edges, from the outline: particles a hair closer than margin + search radius to
// a face (a cell within the margin lists that face's segments: listed), a hair farther than
// margin + search radius + a cell (no cell within the margin lists one: not listed), on all four
// faces and off a corner; then the reuse test at its limit.
TEST_P(NearListStep, ParticlesAtTheMarginAreListedExactlyAsTheBoundAllows) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const double w = 10 * dx, h = 4 * dx;
  const auto tool = test::polygon({{0, 0}, {w, 0}, {w, h}, {0, h}}, 10);
  const ContactModel model(b, tool, parameters());
  const SegmentGridView g = model.grid().view();
  const double allowance = g.cell_size;
  NearList near(b, allowance);
  const ParticleMotionBound motion{0, 0.15 * dx};
  const double margin = near.margin_for(motion);
  EXPECT_DOUBLE_EQ(margin, 0.3 * dx + allowance);
  const double listed_within = (margin + g.search_radius) * (1 - 1e-9);
  const double unlisted_beyond = (margin + g.search_radius * (1 + 1e-6) + g.cell_size) * (1 + 1e-9);
  // expected[i]: listed or not.
  std::vector<double> x, y;
  std::vector<int> expected;
  auto add = [&](double px, double py, int listed) {
    x.push_back(px);
    y.push_back(py);
    expected.push_back(listed);
  };
  for (const auto& [distance, listed] :
       {std::pair{listed_within, 1}, std::pair{unlisted_beyond, 0}}) {
    add(-distance, 0.5 * h, listed);
    add(w + distance, 0.5 * h, listed);
    add(0.5 * w, -distance, listed);
    add(0.5 * w, h + distance, listed);
  }
  add(-unlisted_beyond, -unlisted_beyond, 0);  // off a corner
  add(5 * dx, 2 * dx, 1);                      // inside the tool
  add(-40 * dx, 0, 0);                         // far off
  const std::size_t n = x.size();
  std::vector<double> zero(n, 0), t(n, 500);
  ContactParticleArrays particles(b, x, y, zero, zero, std::vector<double>(n, mass), t);
  std::vector<double> node_temperature(tool.node_count(), 400);
  DeviceArray<double> tool_temperature(b, std::span<const double>(node_temperature));
  ToolMotion tool_motion;
  model.step(particles.view(), tool_motion, dt, tool_temperature.data(), nullptr, near, motion);
  const std::vector<std::uint32_t> listed = near.indices_to_host();
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_EQ(std::count(listed.begin(), listed.end(), std::uint32_t(i)), expected[i])
        << "particle " << i << " at (" << x[i] << ", " << y[i] << ") m";
  EXPECT_EQ(near.builds(), 1);

  // Reuse at its limit: the particles may have moved 2 x bound since; the tool may travel what
  // is left of the margin (less the slack), not more.
  const double left = margin - 2 * motion.displacement;
  tool_motion.position[0] = -left * (1 - 1e-6);
  EXPECT_TRUE(near.holds(n, motion, Vec2{tool_motion.position[0], 0}));
  model.step(particles.view(), tool_motion, dt, tool_temperature.data(), nullptr, near, motion);
  EXPECT_EQ(near.builds(), 1);
  EXPECT_FALSE(near.holds(n, motion, Vec2{-left * (1 + 1e-6), 0}));
  EXPECT_FALSE(near.holds(n, motion, Vec2{0, left * (1 + 1e-6)}));
  EXPECT_FALSE(near.holds(n, ParticleMotionBound{1, motion.displacement}, Vec2{0, 0}))
      << "a new epoch (reordered particles) must rebuild";
  EXPECT_FALSE(near.holds(n - 1, motion, Vec2{0, 0})) << "a new particle count must rebuild";
  EXPECT_FALSE(near.holds(n, ParticleMotionBound{0, -1}, Vec2{0, 0})) << "no bound: rebuild";
  EXPECT_FALSE(near.holds(n, ParticleMotionBound{0, 0.5 * left + motion.displacement}, Vec2{0, 0}))
      << "a larger bound than the build's, using up the margin";
  tool_motion.position[0] = -left * (1 + 1e-6);
  model.step(particles.view(), tool_motion, dt, tool_temperature.data(), nullptr, near, motion);
  EXPECT_EQ(near.builds(), 2);
}

// No particle near the tool: an empty list, no pass; the outputs read zero, the loads untouched.
TEST_P(NearListStep, AnEmptyNearSetLeavesEverythingAtRest) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto tool = test::polygon({{0, 0}, {10 * dx, 0}, {10 * dx, 4 * dx}, {0, 4 * dx}}, 10);
  const ContactModel model(b, tool, parameters());
  std::vector<double> x, y;
  for (int i = 0; i < 50; ++i) {
    x.push_back(-200 * dx + i * dx);
    y.push_back(100 * dx);
  }
  const std::size_t n = x.size();
  std::vector<double> one(n, 1.0), t(n, 900);
  Pair pair(b, x, y, one, one, t, tool.segment_count());
  // Outputs start non-zero (a particle that was in contact before a reordering, say).
  for (DeviceArray<double>* a :
       {&pair.list.contact_force_x, &pair.list.contact_force_y, &pair.list.contact_heat_rate})
    a->copy_from_host(one);
  std::vector<double> node_temperature(tool.node_count(), 400);
  DeviceArray<double> tool_temperature(b, std::span<const double>(node_temperature));
  NearList near(b, model.grid().view().cell_size);
  for (int step = 0; step < 5; ++step) {
    pair.reset_loads(one);
    ToolMotion m;
    m.position[0] = step * 0.01 * dx;
    model.step(pair.full_view(), m, dt, tool_temperature.data(), &pair.full_accumulator);
    model.step(pair.list_view(), m, dt, tool_temperature.data(), &pair.list_accumulator, near,
               ParticleMotionBound{0, 0.1 * dx});
    EXPECT_EQ(near.size(), 0u);
    pair.expect_same_state(0.0, "step " + std::to_string(step));
    for (double v : pair.list_load_x.to_host()) ASSERT_EQ(v, 1.0) << "a load was touched";
    for (double v : pair.list.contact_force_x.to_host()) ASSERT_EQ(v, 0.0);
  }
  for (double v : pair.list_accumulator.integrals()) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(near.builds(), 1);
  EXPECT_DOUBLE_EQ(pair.list_accumulator.accumulated_time(), 5 * dt);
}

// Every particle near the tool (a cloud over and around it): the list holds them all, in order.
// Without a bound the list is rebuilt at every step, with the same results.
TEST_P(NearListStep, AllParticlesNearWithAndWithoutABound) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto tool = make_tool_outline(ToolOutlineSpec{});
  const ContactModel model(b, tool, parameters());
  // A cloud over the tool's edge, kept where it is within reach of the tool at every step (the
  // tool moves 0.1 dx in all), from the outline: over the edge and inside the tool.
  const double reach = model.grid().view().search_radius;
  const Cloud c =
      jittered_cloud(5, -20, 20, -20, 20, 0.45, tool.node_count(), [&](double px, double py) {
        return within_reach(tool, px, py, reach) && within_reach(tool, px - 0.1 * dx, py, reach);
      });
  const std::vector<double>&x = c.x, &y = c.y, &vx = c.vx, &vy = c.vy, &t = c.t;
  const std::size_t n = x.size();
  ASSERT_GT(n, 300u);
  DeviceArray<double> tool_temperature(b, std::span<const double>(c.node_temperature));
  for (const double bound : {0.1 * dx, -1.0}) {
    Pair pair(b, x, y, vx, vy, t, tool.segment_count());
    NearList near(b, model.grid().view().cell_size);
    ToolMotion m;
    m.velocity[0] = 4;
    const int steps = 6;
    for (int step = 0; step < steps; ++step) {
      m.position[0] = step * 4 * dt;
      pair.reset_loads(std::vector<double>(n, 0.0));
      model.step(pair.full_view(), m, dt, tool_temperature.data(), &pair.full_accumulator);
      model.step(pair.list_view(), m, dt, tool_temperature.data(), &pair.list_accumulator, near,
                 ParticleMotionBound{0, bound});
      ASSERT_EQ(near.size(), n);
      const std::vector<std::uint32_t> listed = near.indices_to_host();
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(listed[i], i);
      pair.expect_same_state(tolerance(b), "step " + std::to_string(step));
    }
    pair.expect_same_integrals(tolerance(b));
    EXPECT_EQ(near.builds(), bound < 0 ? steps : 1) << "bound " << bound;
  }
}

// The list step on the device, with 1 to 32 lanes per particle, against the full step on the CPU
// (the backend agreement the other tests assert for the full step), over several rebuilds.
TEST_P(NearListStep, DeviceListStepAgreesWithTheCpuFullStep) {
  COSIM_SKIP_WITHOUT_GPU();  // without a GPU the /cpu case would only repeat the other list tests
  const Backend b = backend(), cpu = Backend::cpu();
  const auto tool = make_tool_outline(ToolOutlineSpec{});
  ContactModel device_model(b, tool, parameters());
  const ContactModel cpu_model(cpu, tool, parameters());
  const Cloud c = jittered_cloud(9, -40, 20, -20, 20, 0.45, tool.node_count());
  const std::vector<double>&x = c.x, &y = c.y, &vx = c.vx, &vy = c.vy, &t = c.t;
  const std::vector<double> masses(x.size(), mass);
  DeviceArray<double> device_temperature(b, std::span<const double>(c.node_temperature)),
      cpu_temperature(cpu, std::span<const double>(c.node_temperature));
  ContactParticleArrays host(cpu, x, y, vx, vy, masses, t);
  InterfaceAccumulator cpu_accumulator(cpu, tool.segment_count());
  ToolMotion m;
  m.velocity[0] = 4;
  const int steps = 40;
  // The tool travels 19.5 dx over the run: several broad-phase cells (4.2 dx for this tool), so
  // the list is rebuilt on travel a few times (the reuse rule: travel since the build <= a cell).
  const double travel_per_step = 0.5 * dx;
  for (int step = 0; step < steps; ++step) {
    m.position[0] = step * travel_per_step;
    cpu_model.step(host.view(), m, dt, cpu_temperature.data(), &cpu_accumulator);
  }
  // Any number of lanes per particle: the same answers.
  for (const unsigned lanes : {1u, 4u, 8u, 32u}) {
    device_model.set_near_list_lanes(lanes);
    ContactParticleArrays device(b, x, y, vx, vy, masses, t);
    InterfaceAccumulator device_accumulator(b, tool.segment_count());
    NearList near(b, device_model.grid().view().cell_size);
    for (int step = 0; step < steps; ++step) {
      m.position[0] = step * travel_per_step;
      device_model.step(device.view(), m, dt, device_temperature.data(), &device_accumulator, near,
                        ParticleMotionBound{0, 0.1 * dx});
    }
    SCOPED_TRACE("lanes " + std::to_string(lanes));
    EXPECT_GT(near.builds(), 2) << "cell " << device_model.grid().view().cell_size << " m";
    EXPECT_LT(near.builds(), steps);
    expect_same_points(device.contact_points.to_host(), host.contact_points.to_host(), 1e-12,
                       "device list vs cpu full");
    expect_same(device.contact_force_x.to_host(), host.contact_force_x.to_host(), 1e-11, "fx");
    expect_same(device.contact_force_y.to_host(), host.contact_force_y.to_host(), 1e-11, "fy");
    expect_same(device.friction_force_x.to_host(), host.friction_force_x.to_host(), 1e-11,
                "friction x");
    expect_same(device.contact_heat_rate.to_host(), host.contact_heat_rate.to_host(), 1e-11,
                "heat rate");
    expect_same_terms(device_accumulator.integrals(), cpu_accumulator.integrals(), 1e-11);
  }
}

// The interface integrals and the force sums of a near-list run: a lattice cut by the real tool
// over 40 steps (contact, conduction and friction heat on many segments).
struct RunSums {
  std::vector<double> integrals;
  ContactForces forces;
};

RunSums near_list_run(const Backend& b, InterfaceSummation summation) {
  const auto tool = make_tool_outline(ToolOutlineSpec{});
  ContactParameters p = parameters();
  p.friction_heat_to_tool = 0.5;
  const ContactModel model(b, tool, p);
  const Cloud c = jittered_cloud(21, -30, 30, -20, 2, 0.3, tool.node_count());
  DeviceArray<double> tool_temperature(b, std::span<const double>(c.node_temperature));
  ContactParticleArrays particles(b, c.x, c.y, c.vx, c.vy, std::vector<double>(c.x.size(), mass),
                                  c.t);
  InterfaceAccumulator accumulator(b, tool.segment_count(), summation);
  NearList near(b, model.grid().view().cell_size);
  ToolMotion m;
  m.velocity[0] = 4;
  RunSums r;
  for (int step = 0; step < 40; ++step) {
    m.position[0] = -10 * dx + step * 0.1 * dx;
    m.position[1] = -1.5 * dx;
    model.step(particles.view(), m, dt, tool_temperature.data(), &accumulator, near,
               ParticleMotionBound{0, 0.0});
    const ContactForces f = model.sum_forces(particles.view());
    r.forces.normal_x += f.normal_x;
    r.forces.normal_y += f.normal_y;
    r.forces.friction_x += f.friction_x;
    r.forces.friction_y += f.friction_y;
  }
  r.integrals = accumulator.integrals();
  return r;
}

// Bitwise the same interface integrals and force sums run to run (the ordered sum: fixed order
// per segment), and the same as the atomic sum to round-off.
TEST_P(NearListStep, InterfaceSumsAreReproducibleRunToRun) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const RunSums first = near_list_run(b, InterfaceSummation::ordered);
  const RunSums second = near_list_run(b, InterfaceSummation::ordered);
  const RunSums atomic = near_list_run(b, InterfaceSummation::atomic);
  ASSERT_EQ(first.integrals.size(), second.integrals.size());
  int non_zero = 0;
  for (std::size_t k = 0; k < first.integrals.size(); ++k) {
    ASSERT_EQ(first.integrals[k], second.integrals[k]) << "integral " << k << " changed";
    non_zero += first.integrals[k] != 0.0;
  }
  EXPECT_GT(non_zero, 100) << "the run must touch many segments' terms";
  EXPECT_EQ(first.forces.normal_x, second.forces.normal_x);
  EXPECT_EQ(first.forces.normal_y, second.forces.normal_y);
  EXPECT_EQ(first.forces.friction_x, second.forces.friction_x);
  EXPECT_EQ(first.forces.friction_y, second.forces.friction_y);
  EXPECT_NE(first.forces.normal_y, 0.0);
  expect_same_terms(first.integrals, atomic.integrals, 1e-12);
}

// SolverContact with a motion bound (over the near list) against SolverContact without one (every
// particle), for a solver in `Real` with the history kept by id (float converts, gathers and
// scatters): the same loads on every particle, every step, and the same force sums.
template <class Real>
void expect_solver_contact_list_is_full(const Backend& b) {
  const auto tool = make_tool_outline(ToolOutlineSpec{});
  const ContactModel model(b, tool, parameters());
  const Cloud c = jittered_cloud(3, -30, 20, -15, 5, 0.45, tool.node_count());
  const std::size_t n = c.x.size();
  auto upload = [&](const std::vector<double>& v) {
    return DeviceArray<Real>(b, std::span<const Real>(std::vector<Real>(v.begin(), v.end())));
  };
  DeviceArray<Real> x = upload(c.x), y = upload(c.y), vx = upload(c.vx), vy = upload(c.vy),
                    m = upload(std::vector<double>(n, mass)), t = upload(c.t);
  std::vector<std::uint32_t> id_host(n);
  std::iota(id_host.begin(), id_host.end(), 0u);
  DeviceArray<std::uint32_t> ids(b, std::span<const std::uint32_t>(id_host));
  DeviceArray<double> tool_temperature(b, std::span<const double>(c.node_temperature));
  SolverParticles<Real> particles;
  particles.count = n;
  particles.id = ids.data();
  particles.x = x.data();
  particles.y = y.data();
  particles.velocity_x = vx.data();
  particles.velocity_y = vy.data();
  particles.mass = m.data();
  particles.temperature = t.data();
  SolverContact<Real> listed(model, n), full(model, n);
  DeviceArray<Real> listed_x(b, n), listed_y(b, n), listed_heat(b, n);
  DeviceArray<Real> full_x(b, n), full_y(b, n), full_heat(b, n);
  const double tolerance = b.is_cuda() ? 1e-6 : 0.0;  // float loads: one rounding apart at most
  const int steps = 30;
  for (int step = 0; step < steps; ++step) {
    for (DeviceArray<Real>* a : {&listed_x, &listed_y, &listed_heat, &full_x, &full_y, &full_heat})
      a->set_zero();
    ToolMotion motion;
    motion.position[0] = -5 * dx + step * 0.1 * dx;
    motion.velocity[0] = 0.1 * dx / dt;
    SolverParticles<Real> with_bound = particles;
    with_bound.motion_bound = ParticleMotionBound{0, 0.0};  // the particles do not move here
    listed.step(with_bound, SolverLoads<Real>{listed_x.data(), listed_y.data(), listed_heat.data()},
                motion, dt, tool_temperature.data(), nullptr);
    full.step(particles, SolverLoads<Real>{full_x.data(), full_y.data(), full_heat.data()}, motion,
              dt, tool_temperature.data(), nullptr);
    const std::string when = "step " + std::to_string(step);
    auto as_double = [](const DeviceArray<Real>& a) {
      const std::vector<Real> h = a.to_host();
      return std::vector<double>(h.begin(), h.end());
    };
    expect_same(as_double(listed_x), as_double(full_x), tolerance, when + ": load x");
    expect_same(as_double(listed_y), as_double(full_y), tolerance, when + ": load y");
    expect_same(as_double(listed_heat), as_double(full_heat), tolerance, when + ": heat");
    const ContactForces a = listed.last_forces(), f = full.last_forces();
    const double scale = std::abs(f.normal_x) + std::abs(f.normal_y);
    EXPECT_NEAR(a.normal_x, f.normal_x, 1e-12 * scale) << when;
    EXPECT_NEAR(a.normal_y, f.normal_y, 1e-12 * scale) << when;
    EXPECT_NEAR(a.friction_x, f.friction_x, 1e-12 * scale) << when;
    EXPECT_NEAR(a.friction_y, f.friction_y, 1e-12 * scale) << when;
    if (step == steps - 1) {
      EXPECT_GT(scale, 0.0) << "the tool must press into the cloud";
    }
  }
  EXPECT_EQ(listed.near_list().steps(), steps);
  EXPECT_LT(listed.near_list().builds(), steps / 3);
}

TEST_P(NearListStep, SolverContactOverTheListInFloatAndByIdIsTheFullStep) {
  COSIM_SKIP_WITHOUT_GPU();
  expect_solver_contact_list_is_full<float>(backend());
  expect_solver_contact_list_is_full<double>(backend());
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(NearListStep);

}  // namespace
}  // namespace cosim::contact
