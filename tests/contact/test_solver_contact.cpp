// SolverContact, the contact step for a solver that reorders its particles: a pressed particle
// dragged below the friction limit sticks only if its friction history follows it; with the
// solver's arrays shuffled before every step, its motion must be the same as with the contact
// library's own fixed-order arrays, and the loads must land on the right particles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "backend_params.hpp"
#include "contact_test_support.hpp"
#include "cosim/contact/particle_arrays.hpp"
#include "cosim/contact/solver_particles.hpp"

namespace cosim::contact {
namespace {

constexpr double dx = 2e-6, mass = 4430 * dx * dx, dt = 1e-9, kappa = 0.02, mu = 0.35;

class SolverContactOrder : public testing::OnEachBackend {};

TEST_P(SolverContactOrder, FrictionHistoryFollowsShuffledParticles) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto tool = test::polygon(
      {{-400 * dx, -20 * dx}, {400 * dx, -20 * dx}, {400 * dx, 0}, {-400 * dx, 0}}, 40);
  ContactParameters p;
  p.penalty_stiffness = kappa;
  p.friction_coefficient = mu;
  p.contact_length = dx;
  p.thermal_contact_distance = 0.5 * dx;
  const ContactModel model(b, tool, p);
  const double load = kappa * mass * 0.01 * dx / (dt * dt), drag = 0.4 * mu * load;
  // Particle 0 pressed into the top face and dragged; particles 1..5 far above the tool.
  const int n = 6, steps = 600;
  std::vector<double> x(n), y(n), vx(n, 0), vy(n, 0);
  for (int k = 0; k < n; ++k) {
    x[k] = k * 3 * dx;
    y[k] = k == 0 ? -load * dt * dt / (kappa * mass) : 50 * dx;
  }
  // Reference: the library's fixed-order arrays, the particle alone.
  std::vector<double> rx{x[0]}, ry{y[0]}, rvx{0}, rvy{0};
  ContactParticleArrays reference(b, rx, ry, rvx, rvy, {mass}, {300});
  // The solver: its arrays in a new random order before every step.
  SolverContact<double> contact(model, n);
  std::mt19937 rng(3);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  double largest_difference = 0, largest_offset = 0;
  for (int step = 0; step < steps; ++step) {
    reference.x.copy_from_host(rx);
    reference.y.copy_from_host(ry);
    reference.velocity_x.copy_from_host(rvx);
    reference.velocity_y.copy_from_host(rvy);
    model.step(reference.view(false), ToolMotion{}, dt, nullptr, nullptr);
    const double fx =
        reference.contact_force_x.to_host()[0] + reference.friction_force_x.to_host()[0];
    const double fy =
        reference.contact_force_y.to_host()[0] + reference.friction_force_y.to_host()[0];
    rvx[0] += dt * (fx + drag) / mass;
    rvy[0] += dt * (fy - load) / mass;
    rx[0] += dt * rvx[0];
    ry[0] += dt * rvy[0];

    std::shuffle(order.begin(), order.end(), rng);
    std::vector<double> sx(n), sy(n), svx(n), svy(n), sm(n, mass);
    for (int i = 0; i < n; ++i) {
      sx[i] = x[order[i]];
      sy[i] = y[order[i]];
      svx[i] = vx[order[i]];
      svy[i] = vy[order[i]];
    }
    DeviceArray<std::uint32_t> ids(b, std::span<const std::uint32_t>(order));
    DeviceArray<double> px(b, std::span<const double>(sx)), py(b, std::span<const double>(sy)),
        dvx(b, std::span<const double>(svx)), dvy(b, std::span<const double>(svy)),
        dm(b, std::span<const double>(sm)), load_x(b, n), load_y(b, n);
    load_x.set_zero();
    load_y.set_zero();
    SolverParticles<double> particles;
    particles.count = n;
    particles.id = ids.data();
    particles.x = px.data();
    particles.y = py.data();
    particles.velocity_x = dvx.data();
    particles.velocity_y = dvy.data();
    particles.mass = dm.data();
    contact.step(particles, SolverLoads<double>{load_x.data(), load_y.data(), nullptr},
                 ToolMotion{}, dt, nullptr, nullptr);
    const auto lx = load_x.to_host(), ly = load_y.to_host();
    for (int i = 0; i < n; ++i) {
      const std::uint32_t id = order[i];
      if (id != 0) {
        ASSERT_EQ(lx[i], 0.0) << "step " << step << ": a far particle got a load";
        ASSERT_EQ(ly[i], 0.0);
        continue;
      }
      vx[0] += dt * (lx[i] + drag) / mass;
      vy[0] += dt * (ly[i] - load) / mass;
      x[0] += dt * vx[0];
      y[0] += dt * vy[0];
    }
    largest_difference =
        std::max({largest_difference, std::abs(x[0] - rx[0]), std::abs(y[0] - ry[0])});
    largest_offset = std::max(largest_offset, std::abs(x[0]));
  }
  // The same kernel and the same host update on both sides: the same trajectory (to round-off).
  EXPECT_LE(largest_difference, 1e-12 * dx);
  // And it did stick: within twice the stick spring's offset F dt^2 / m.
  EXPECT_LE(largest_offset, 2.5 * drag * dt * dt / mass);
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(SolverContactOrder);

}  // namespace
}  // namespace cosim::contact
