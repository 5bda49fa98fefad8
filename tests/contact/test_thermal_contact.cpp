// Thermal contact on each backend: the heat the particles lose equals what the tool's node-to-
// surface terms receive, to round-off; friction heat is split as asked; a particle resting half a
// spacing from the tool relaxes as the analytic exponential; the exact update stays bounded at
// hc = 1e8 for any step, and any window of steps equals one step of the window's length.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "contact_test_support.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/particle_arrays.hpp"
#include "cosim/contact/thermal_contact.hpp"
#include "cosim/contact/tool_outline.hpp"

namespace cosim::contact {
namespace {

using test::polygon;

constexpr double dx = 2e-6, rho = 4430, cp = 526, mass = rho * dx * dx;

ContactParameters thermal_parameters(double hc, ThermalUpdate update) {
  ContactParameters p;
  p.contact_conductance = hc;
  p.contact_length = dx;
  p.thermal_contact_distance = 0.5 * dx;
  p.specific_heat = cp;
  p.thermal_update = update;
  return p;
}

// What the FEM side receives over the window from the message, with the Robin terms applied to
// the tool's own nodal temperatures: sum over segments of (F - H T) at both nodes, times the
// window's length [J/m]. Long double, so the reference adds no round-off of its own.
long double heat_received_by_tool(const coupling::WorkpieceToTool& m,
                                  const coupling::InterfaceDefinition& d,
                                  const std::vector<double>& node_temperature) {
  long double total = 0;
  for (std::size_t s = 0; s < d.segment_count(); ++s) {
    const long double ta = node_temperature[d.segment_nodes[2 * s]];
    const long double tb = node_temperature[d.segment_nodes[2 * s + 1]];
    total +=
        (m.weighted_temperature_a[s] - m.contact_matrix_aa[s] * ta - m.contact_matrix_ab[s] * tb) +
        (m.weighted_temperature_b[s] - m.contact_matrix_ab[s] * ta - m.contact_matrix_bb[s] * tb);
  }
  return total * m.length;
}

// A tool whose flat top face is y = 0, 20 spacings wide.
coupling::InterfaceDefinition flat_tool() {
  return polygon({{-10 * dx, -10 * dx}, {10 * dx, -10 * dx}, {10 * dx, 0}, {-10 * dx, 0}}, 5);
}

class ThermalContact : public testing::OnEachBackend {};

// Particles around the rounded edge of a real tool outline (penetrating, resting within the
// contact distance, and away), random temperatures, random but fixed nodal tool temperatures;
// 20 steps. Three books must agree: the particles' own heat_out, their temperature change
// m cp (T_0 - T_end), and the tool side's F - H T.
TEST_P(ThermalContact, HeatLostByParticlesIsHeatReceivedByTheTool) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  ToolOutlineSpec spec;
  const auto definition = make_tool_outline(spec);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3), hot(600, 1200), warm(300, 500);
  std::vector<double> node_temperature(definition.node_count());
  for (double& t : node_temperature) t = warm(rng);
  std::vector<double> x, y, temperature;
  for (int j = -12; j <= 12; ++j)
    for (int i = -12; i <= 12; ++i) {
      x.push_back((i + jitter(rng)) * dx);
      y.push_back((j + jitter(rng)) * dx);
      temperature.push_back(hot(rng));
    }
  const std::size_t n = x.size();
  struct Case {
    double hc, dt;
    ThermalUpdate update;
  };
  for (const Case& c :
       {Case{1e6, 1e-8, ThermalUpdate::exponential}, Case{1e7, 1e-8, ThermalUpdate::explicit_rate},
        Case{1e8, 1e-8, ThermalUpdate::exponential}, Case{1e8, 1e-8, ThermalUpdate::explicit_rate},
        Case{1e8, 1e-6, ThermalUpdate::exponential}}) {
    char name_buffer[96];
    std::snprintf(name_buffer, sizeof name_buffer, "hc %.0e W/(m2 K), dt %.0e s, %s", c.hc, c.dt,
                  c.update == ThermalUpdate::exponential ? "exponential" : "explicit");
    const std::string name = name_buffer;
    SCOPED_TRACE(name);
    const ContactModel model(b, definition, thermal_parameters(c.hc, c.update));
    ContactParticleArrays particles(b, x, y, std::vector<double>(n, 0), std::vector<double>(n, 0),
                                    std::vector<double>(n, mass), temperature);
    DeviceArray<double> tool_temperature(b, std::span<const double>(node_temperature));
    InterfaceAccumulator accumulator(b, definition.segment_count());
    std::vector<double> t = temperature;
    const int steps = 20;
    int paired = 0;
    for (int step = 0; step < steps; ++step) {
      particles.temperature.copy_from_host(t);
      model.step(particles.view(), ToolMotion{}, c.dt, tool_temperature.data(), &accumulator);
      const auto rate = particles.contact_heat_rate.to_host();
      for (std::size_t i = 0; i < n; ++i) t[i] += rate[i] * c.dt / (mass * cp);
      if (step == 0)
        for (const ContactPoint& p : particles.contact_points.to_host())
          paired += p.thermal_segment >= 0;
    }
    const double origin[2] = {0, 0};
    const coupling::WorkpieceToTool message = accumulator.finish_window(0, 0.0, origin);
    EXPECT_DOUBLE_EQ(message.length, steps * c.dt);
    long double particle_loss = 0;
    for (std::size_t i = 0; i < n; ++i)
      particle_loss += (long double)(mass * cp) * (temperature[i] - t[i]);
    const long double received = heat_received_by_tool(message, definition, node_temperature);
    std::printf("%s: %d pairs, heat out of particles %.12e J/m, into tool %.12e J/m\n",
                name.c_str(), paired, message.heat_out_of_workpiece, double(received));
    EXPECT_GT(paired, 20);
    EXPECT_GT(received, 0);
    EXPECT_NEAR(double(received), message.heat_out_of_workpiece, 1e-12 * double(received));
    // The temperature book carries the round-off of T + dT (T ~ 1e3 K): 1e-12 of the heat.
    EXPECT_NEAR(double(particle_loss), double(received), 1e-12 * double(received));
    EXPECT_EQ(message.friction_heat_to_tool, 0.0);  // at rest: no friction
  }
}

// Penetrating particles sliding along the tool: the friction power eta |f . v_s| is split, beta
// to the tool (to the segment's nodes) and 1 - beta to the particle, and none is lost.
TEST_P(ThermalContact, FrictionHeatIsSplitBetweenParticleAndTool) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto definition =
      polygon({{-40 * dx, -10 * dx}, {40 * dx, -10 * dx}, {40 * dx, 0}, {-40 * dx, 0}}, 20);
  ContactParameters p = thermal_parameters(0.0, ThermalUpdate::exponential);
  p.friction_heat_fraction = 0.9;
  p.friction_heat_to_tool = 0.3;
  const ContactModel model(b, definition, p);
  std::vector<double> x, y, vx, vy;
  for (int i = 0; i < 30; ++i) {
    x.push_back((i - 15) * dx);
    y.push_back(-0.01 * dx * (1 + i % 3));
    vx.push_back(2.0 + 0.1 * i);
    vy.push_back(-0.5);
  }
  const std::size_t n = x.size();
  ContactParticleArrays particles(b, x, y, vx, vy, std::vector<double>(n, mass),
                                  std::vector<double>(n, 300));
  InterfaceAccumulator accumulator(b, definition.segment_count());
  const double dt = 1e-9;
  model.step(particles.view(), ToolMotion{}, dt, nullptr, &accumulator);
  const auto fx = particles.friction_force_x.to_host(), fy = particles.friction_force_y.to_host();
  const auto rate = particles.contact_heat_rate.to_host();
  long double power = 0, particle_share = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // The face's normal is +y: v_s = (vx, 0).
    power += 0.9L * std::abs(fx[i] * vx[i] + fy[i] * 0.0);
    particle_share += rate[i];
  }
  const double origin[2] = {0, 0};
  const auto message = accumulator.finish_window(0, 0.0, origin);
  EXPECT_GT(power, 0);
  EXPECT_NEAR(message.friction_heat_to_tool, double(0.3L * power * dt), 1e-12 * double(power * dt));
  EXPECT_NEAR(double(particle_share), double(0.7L * power), 1e-12 * double(power));
  EXPECT_EQ(message.heat_out_of_workpiece, 0.0);
}

// One particle resting half a spacing above a flat face (no penetration: the two-body test's
// situation) at 1000 K, the tool held at 300 K. Exponential update: the analytic relaxation
// T_tool + (T_0 - T_tool) exp(-hc l_p t / (m cp)) to round-off; explicit: within its first-order
// error.
TEST_P(ThermalContact, RestingParticleRelaxesAsTheAnalyticExponential) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto definition = flat_tool();
  const std::vector<double> node_temperature(definition.node_count(), 300.0);
  DeviceArray<double> tool_temperature(b, std::span<const double>(node_temperature));
  const double hc = 1e7, t0 = 1000, dt = 1e-9;
  const double x_step = contact_stiffness(hc, dx, dt, mass, cp);
  for (ThermalUpdate update : {ThermalUpdate::exponential, ThermalUpdate::explicit_rate}) {
    const ContactModel model(b, definition, thermal_parameters(hc, update));
    ContactParticleArrays particle(b, {0.3 * dx}, {0.5 * dx}, {0}, {0}, {mass}, {t0});
    double t = t0;
    const int steps = int(1.0 / x_step);  // one time constant
    for (int step = 0; step < steps; ++step) {
      particle.temperature.copy_from_host(std::vector<double>{t});
      model.step(particle.view(), ToolMotion{}, dt, tool_temperature.data(), nullptr);
      ASSERT_EQ(particle.contact_points.to_host()[0].thermal_segment >= 0, true);
      ASSERT_EQ(particle.contact_points.to_host()[0].inside, 0);
      t += particle.contact_heat_rate.to_host()[0] * dt / (mass * cp);
    }
    const double exact = 300 + (t0 - 300) * std::exp(-hc * dx * steps * dt / (mass * cp));
    if (update == ThermalUpdate::exponential)
      EXPECT_NEAR(t, exact, 1e-10 * t0);
    else
      EXPECT_NEAR(t, exact, x_step * (t0 - 300));
  }
}

// The two-body test's particles: a row resting half a spacing below a flat face, every particle's
// temperature held at 1000 K (flagged), the tool at 20 K, hc = 1e6, 1e7, 1e8 and a step where
// x = hc dt / (rho cp dx) is 0.09 to 9. Under the exponential update a held particle must conduct
// the analytic flux hc l_p (T_p - T_tool), as the explicit update does, and the message must carry
// the same heat; an unflagged particle in the same row keeps the effective conductance
// hc l_p (1 - e^-x) / x (the old under-count for a reservoir: 4% at x = 0.09, 88% at x = 9).
TEST_P(ThermalContact, HeldParticlesConductTheFullFluxUnderTheExponentialUpdate) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto definition = flat_tool();
  const std::vector<double> node_temperature(definition.node_count(), 20.0);
  DeviceArray<double> tool_temperature(b, std::span<const double>(node_temperature));
  constexpr std::uint8_t held_flag = 2;  // any bit: the caller names it
  const std::size_t n = 8;
  std::vector<double> x, y;
  std::vector<std::uint8_t> flags;
  for (std::size_t i = 0; i < n; ++i) {
    x.push_back((double(i) - 3.5) * dx);
    y.push_back(-0.5 * dx);
    flags.push_back(i == 0 ? std::uint8_t(1) : std::uint8_t(held_flag | 1));  // 0: not held
  }
  DeviceArray<std::uint8_t> device_flags(b, std::span<const std::uint8_t>(flags));
  const double dt = 5e-7 * (dx / 2.5e-6);  // the two-body step, scaled with the spacing
  for (double hc : {1e6, 1e7, 1e8}) {
    const double x_step = contact_stiffness(hc, dx, dt, mass, cp);
    const double full = hc * dx * (1000.0 - 20.0);  // [W/m] the analytic flux per particle
    SCOPED_TRACE("hc " + std::to_string(hc) + ", x = " + std::to_string(x_step));
    double heat_by_update[2] = {0, 0};
    for (ThermalUpdate update : {ThermalUpdate::exponential, ThermalUpdate::explicit_rate}) {
      const ContactModel model(b, definition, thermal_parameters(hc, update));
      ContactParticleArrays particles(b, x, y, std::vector<double>(n, 0), std::vector<double>(n, 0),
                                      std::vector<double>(n, mass), std::vector<double>(n, 1000.0));
      ContactParticles view = particles.view();
      view.flags = device_flags.data();
      view.fixed_temperature_flag = held_flag;
      InterfaceAccumulator accumulator(b, definition.segment_count());
      model.step(view, ToolMotion{}, dt, tool_temperature.data(), &accumulator);
      const auto rate = particles.contact_heat_rate.to_host();
      for (std::size_t i = 1; i < n; ++i) EXPECT_NEAR(-rate[i], full, 1e-12 * full) << i;
      const double unheld =
          update == ThermalUpdate::exponential ? full * exponential_factor(x_step) : full;
      EXPECT_NEAR(-rate[0], unheld, 1e-12 * full);
      const double origin[2] = {0, 0};
      const auto message = accumulator.finish_window(0, 0.0, origin);
      const double expected = (double(n - 1) * full + unheld) * dt;
      EXPECT_NEAR(message.heat_out_of_workpiece, expected, 1e-12 * expected);
      EXPECT_NEAR(double(heat_received_by_tool(message, definition, node_temperature)), expected,
                  1e-12 * expected);
      heat_by_update[update == ThermalUpdate::exponential ? 0 : 1] = message.heat_out_of_workpiece;
    }
    std::printf(
        "hc %.0e, x = %.3g: heat of 7 held + 1 free particle in one step: exponential "
        "%.12e J/m, explicit %.12e J/m\n",
        hc, x_step, heat_by_update[0], heat_by_update[1]);
  }
}

// hc = 1e8 and windows of 1, 10, 100 and 1000 steps of a step that breaks the explicit bound
// (x = hc dt / (rho cp dx) = 3): the exponential update never leaves [T_tool, T_0], and a window
// of N steps ends where one step of the window's length does. The explicit update, for contrast,
// overshoots the tool temperature at this step.
TEST_P(ThermalContact, StiffContactStaysBoundedForAnyWindow) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto definition = flat_tool();
  const std::vector<double> node_temperature(definition.node_count(), 300.0);
  DeviceArray<double> tool_temperature(b, std::span<const double>(node_temperature));
  const double hc = 1e8, t0 = 1000;
  const double dt = 3.0 * mass * cp / (hc * dx);  // x = 3 per step
  auto run = [&](ThermalUpdate update, int steps, double step_length) {
    const ContactModel model(b, definition, thermal_parameters(hc, update));
    ContactParticleArrays particle(b, {0.1 * dx}, {-0.05 * dx}, {0}, {0}, {mass}, {t0});
    double t = t0, lowest = t0, highest = t0;
    for (int step = 0; step < steps; ++step) {
      particle.temperature.copy_from_host(std::vector<double>{t});
      model.step(particle.view(), ToolMotion{}, step_length, tool_temperature.data(), nullptr);
      t += particle.contact_heat_rate.to_host()[0] * step_length / (mass * cp);
      lowest = std::min(lowest, t);
      highest = std::max(highest, t);
    }
    return std::array<double, 3>{t, lowest, highest};
  };
  EXPECT_LT(run(ThermalUpdate::explicit_rate, 1, dt)[0], 300.0);  // 1000 - 3 * 700 < 300
  const double tolerance = 1e-12 * (t0 - 300);
  for (int window : {1, 10, 100, 1000}) {
    const auto many = run(ThermalUpdate::exponential, window, dt / window);
    const auto one = run(ThermalUpdate::exponential, 1, dt);
    std::printf(
        "hc 1e8, window of %4d steps: T = %.15f K, one-step window %.15f K, difference %.3e K\n",
        window, many[0], one[0], many[0] - one[0]);
    EXPECT_GE(many[1], 300.0 - tolerance) << window << " steps";
    EXPECT_LE(many[2], t0 + tolerance) << window << " steps";
    EXPECT_NEAR(many[0], one[0], 1e-9 * (t0 - 300)) << window << " steps";
    EXPECT_NEAR(one[0], 300 + 700 * std::exp(-3.0), tolerance);
  }
  // Far beyond: x = 3e4 per step still lands on the tool temperature, not past it.
  const auto huge = run(ThermalUpdate::exponential, 5, 1e4 * dt);
  EXPECT_GE(huge[1], 300.0 - tolerance);
  EXPECT_NEAR(huge[0], 300.0, tolerance);
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(ThermalContact);

}  // namespace
}  // namespace cosim::contact
