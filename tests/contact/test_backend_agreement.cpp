// The full contact step (geometry, mechanics, thermal accumulation) on the backend under test
// against the same step on the CPU backend, in double: contact pairs equal, values to round-off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/particle_arrays.hpp"
#include "cosim/contact/tool_outline.hpp"

namespace cosim::contact {
namespace {

struct StepResult {
  std::vector<ContactPoint> points;
  std::vector<double> force_x, force_y, friction_x, friction_y, heat_rate;
  coupling::WorkpieceToTool message;
};

// Particles around a real tool's edge, moving, at random temperatures; three steps with friction
// history, then the window's interface data.
StepResult run_steps(const Backend& backend) {
  const double dx = 2e-6, mass = 4430 * dx * dx;
  const auto tool = make_tool_outline(ToolOutlineSpec{});
  ContactParameters p;
  p.contact_conductance = 1e8;
  p.contact_length = dx;
  p.thermal_contact_distance = 0.5 * dx;
  const ContactModel model(backend, tool, p);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.45, 0.45), speed(-3, 3), hot(300, 1300);
  std::vector<double> x, y, vx, vy, t;
  for (int j = -15; j <= 15; ++j)
    for (int i = -15; i <= 15; ++i) {
      x.push_back((i + jitter(rng)) * dx);
      y.push_back((j + jitter(rng)) * dx);
      vx.push_back(speed(rng));
      vy.push_back(speed(rng));
      t.push_back(hot(rng));
    }
  std::vector<double> node_temperature(tool.node_count());
  for (double& value : node_temperature) value = hot(rng);
  DeviceArray<double> tool_temperature(backend, std::span<const double>(node_temperature));
  ContactParticleArrays particles(backend, x, y, vx, vy, std::vector<double>(x.size(), mass), t);
  InterfaceAccumulator accumulator(backend, tool.segment_count());
  ToolMotion motion;
  motion.velocity[0] = 4.0;
  for (int step = 0; step < 3; ++step) {
    model.step(particles.view(), motion, 1e-10, tool_temperature.data(), &accumulator);
    motion.position[0] += 4e-10;
  }
  StepResult r;
  r.points = particles.contact_points.to_host();
  r.force_x = particles.contact_force_x.to_host();
  r.force_y = particles.contact_force_y.to_host();
  r.friction_x = particles.friction_force_x.to_host();
  r.friction_y = particles.friction_force_y.to_host();
  r.heat_rate = particles.contact_heat_rate.to_host();
  const double origin[2] = {0, 0};
  r.message = accumulator.finish_window(0, 0.0, origin);
  return r;
}

void expect_close(const std::vector<double>& a, const std::vector<double>& b,
                  const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  double scale = 0;
  for (double v : b) scale = std::max(scale, std::abs(v));
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_NEAR(a[i], b[i], 1e-11 * scale + 1e-300) << what << " [" << i << "]";
}

class BackendAgreement : public testing::OnEachBackend {};

TEST_P(BackendAgreement, ContactStepMatchesTheCpuBackend) {
  COSIM_SKIP_WITHOUT_GPU();
  if (GetParam() == BackendKind::cpu)
    GTEST_SKIP() << "the CPU backend is this comparison's reference";
  const StepResult device = run_steps(backend());
  const StepResult host = run_steps(Backend::cpu());
  int pairs = 0;
  for (std::size_t i = 0; i < host.points.size(); ++i) {
    ASSERT_EQ(device.points[i].segment, host.points[i].segment) << "particle " << i;
    ASSERT_EQ(device.points[i].inside, host.points[i].inside) << "particle " << i;
    ASSERT_EQ(device.points[i].thermal_segment, host.points[i].thermal_segment) << "particle " << i;
    EXPECT_NEAR(device.points[i].distance, host.points[i].distance, 1e-20) << "particle " << i;
    EXPECT_NEAR(device.points[i].weight_b, host.points[i].weight_b, 1e-12) << "particle " << i;
    pairs += host.points[i].thermal_segment >= 0;
  }
  EXPECT_GT(pairs, 50);
  expect_close(device.force_x, host.force_x, "penalty force x");
  expect_close(device.force_y, host.force_y, "penalty force y");
  expect_close(device.friction_x, host.friction_x, "friction x");
  expect_close(device.friction_y, host.friction_y, "friction y");
  expect_close(device.heat_rate, host.heat_rate, "heat rate");
  expect_close(device.message.contact_matrix_aa, host.message.contact_matrix_aa, "H_aa");
  expect_close(device.message.contact_matrix_ab, host.message.contact_matrix_ab, "H_ab");
  expect_close(device.message.contact_matrix_bb, host.message.contact_matrix_bb, "H_bb");
  expect_close(device.message.weighted_temperature_a, host.message.weighted_temperature_a, "F_a");
  expect_close(device.message.weighted_temperature_b, host.message.weighted_temperature_b, "F_b");
  expect_close(device.message.friction_heat_a, host.message.friction_heat_a, "G_a");
  expect_close(device.message.friction_heat_b, host.message.friction_heat_b, "G_b");
  EXPECT_NEAR(device.message.heat_out_of_workpiece, host.message.heat_out_of_workpiece,
              1e-11 * std::abs(host.message.heat_out_of_workpiece));
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(BackendAgreement);

}  // namespace
}  // namespace cosim::contact
