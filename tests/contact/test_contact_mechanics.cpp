// Mechanical contact on each backend, with small particle models written here (no SPH solver
// needed): a block pushed against a flat tool carries the load; a particle dragged along the tool
// slides at mu N above the limit and sticks below it; a moving tool carries a pressed particle.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "backend_params.hpp"
#include "contact_test_support.hpp"
#include "cosim/contact/contact_model.hpp"
#include "cosim/contact/mechanical_contact.hpp"
#include "cosim/contact/particle_arrays.hpp"

namespace cosim::contact {
namespace {

using test::polygon;

constexpr double dx = 2e-6, rho = 4430, mass = rho * dx * dx, dt = 1e-9, kappa = 0.02, mu = 0.35;

ContactParameters mechanical_parameters() {
  ContactParameters p;
  p.penalty_stiffness = kappa;
  p.friction_coefficient = mu;
  p.contact_length = dx;
  p.thermal_contact_distance = 0.5 * dx;
  return p;
}

class ContactMechanics : public testing::OnEachBackend {};

// A 10 x 6 block of particles joined by damped springs to their 8 neighbours, pushed up by a
// body force (the load P) against the flat underside of a tool at y = 0. At rest, the tool must
// push back with P: the summed contact force equals the load (the spec asks within 2%).
TEST_P(ContactMechanics, BlockPressedAgainstAFlatToolCarriesTheLoad) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const auto tool =
      polygon({{-20 * dx, 0}, {20 * dx, 0}, {20 * dx, 10 * dx}, {-20 * dx, 10 * dx}}, 8);
  const ContactModel model(b, tool, mechanical_parameters());
  const int nx = 10, ny = 6, n = nx * ny;
  std::vector<double> x(n), y(n), vx(n, 0), vy(n, 0), m(n, mass), t(n, 300);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      x[j * nx + i] = (i - 4.5) * dx;
      y[j * nx + i] = -(ny - 1 - j + 0.5) * dx;  // top row half a spacing below the tool
    }
  // Load: what puts the top row 2% of a spacing into the tool through the penalty law.
  const double load = nx * kappa * mass * 0.02 * dx / (dt * dt);  // [N/m]
  const double body_force = load / n;
  const double spring = 0.05 * mass / (dt * dt), damper = 0.3 * std::sqrt(spring * mass);
  const double global_damping = 0.02 / dt;
  struct Spring {
    int a, b;
    double rest;
  };
  std::vector<Spring> springs;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int k = j * nx + i;
      if (i + 1 < nx) springs.push_back({k, k + 1, dx});
      if (j + 1 < ny) springs.push_back({k, k + nx, dx});
      if (i + 1 < nx && j + 1 < ny) springs.push_back({k, k + nx + 1, std::sqrt(2.0) * dx});
      if (i > 0 && j + 1 < ny) springs.push_back({k, k + nx - 1, std::sqrt(2.0) * dx});
    }
  ContactParticleArrays particles(b, x, y, vx, vy, m, t);
  const ContactParticles view = particles.view(false);
  ContactForces forces, mean_forces;
  InterfaceAccumulator accumulator(b, tool.segment_count());
  const int steps = 4000, averaged = 500;
  for (int step = 0; step < steps; ++step) {
    particles.x.copy_from_host(x);
    particles.y.copy_from_host(y);
    particles.velocity_x.copy_from_host(vx);
    particles.velocity_y.copy_from_host(vy);
    const bool last_window = step >= steps - averaged;
    model.step(view, ToolMotion{}, dt, nullptr, last_window ? &accumulator : nullptr);
    if (last_window) {
      const ContactForces now = model.sum_forces(view);
      mean_forces.normal_x += now.normal_x / averaged;
      mean_forces.normal_y += now.normal_y / averaged;
      mean_forces.friction_x += now.friction_x / averaged;
      mean_forces.friction_y += now.friction_y / averaged;
      forces = now;
    }
    const auto fx = particles.contact_force_x.to_host(), fy = particles.contact_force_y.to_host();
    const auto gx = particles.friction_force_x.to_host(), gy = particles.friction_force_y.to_host();
    std::vector<double> ax(n), ay(n);
    for (int k = 0; k < n; ++k) {
      ax[k] = (fx[k] + gx[k]) / mass - global_damping * vx[k];
      ay[k] = (fy[k] + gy[k] + body_force) / mass - global_damping * vy[k];
    }
    for (const Spring& s : springs) {
      const double rx = x[s.b] - x[s.a], ry = y[s.b] - y[s.a], r = std::hypot(rx, ry);
      const double ux = rx / r, uy = ry / r;
      const double f =
          spring * (r - s.rest) + damper * ((vx[s.b] - vx[s.a]) * ux + (vy[s.b] - vy[s.a]) * uy);
      ax[s.a] += f * ux / mass;
      ay[s.a] += f * uy / mass;
      ax[s.b] -= f * ux / mass;
      ay[s.b] -= f * uy / mass;
    }
    for (int k = 0; k < n; ++k) {
      vx[k] += dt * ax[k];
      vy[k] += dt * ay[k];
      x[k] += dt * vx[k];
      y[k] += dt * vy[k];
    }
  }
  const double reaction = -(forces.normal_y + forces.friction_y);  // the tool pushes down
  std::printf("block pressed by a flat tool: load %.6e N/m, reaction %.6e N/m, error %.3e\n", load,
              reaction, std::abs(reaction - load) / load);
  EXPECT_NEAR(reaction, load, 0.02 * load);
  EXPECT_NEAR(forces.normal_x + forces.friction_x, 0.0, 1e-6 * load);
  const double direction[2] = {1, 0};
  EXPECT_NEAR(cutting_forces(forces, direction).passive, load, 0.02 * load);
  // The window average the accumulator keeps per segment (atomics) equals the mean of the
  // per-step reductions over the same steps.
  const double origin[2] = {0, 0};
  accumulator.finish_window(0, 0.0, origin);
  const ContactForces& window = accumulator.window_forces();
  EXPECT_NEAR(window.normal_y, mean_forces.normal_y, 1e-12 * load);
  EXPECT_NEAR(window.normal_x, mean_forces.normal_x, 1e-12 * load);
  EXPECT_NEAR(window.friction_x, mean_forces.friction_x, 1e-12 * load);
  EXPECT_NEAR(window.friction_y, mean_forces.friction_y, 1e-12 * load);
  EXPECT_NEAR(-window.normal_y, load, 0.02 * load);
}

// One particle on the flat top face (y = 0) of a tool, pressed down by P and sitting at the
// penalty law's equilibrium depth, dragged along +x by F. Returns the particle's x velocity and
// position and the friction force after each step.
struct DragHistory {
  std::vector<double> velocity, position, friction_x, friction_y, normal;
};

DragHistory drag(const Backend& b, double load, double drag_force, double tool_speed, int steps) {
  const auto tool =
      polygon({{-400 * dx, -20 * dx}, {400 * dx, -20 * dx}, {400 * dx, 0}, {-400 * dx, 0}}, 40);
  const ContactModel model(b, tool, mechanical_parameters());
  const double depth = load * dt * dt / (kappa * mass);
  std::vector<double> x{0}, y{-depth}, vx{0}, vy{0};
  ContactParticleArrays particle(b, x, y, vx, vy, {mass}, {300});
  const ContactParticles view = particle.view(false);
  DragHistory history;
  ToolMotion motion;
  motion.velocity[0] = tool_speed;
  for (int step = 0; step < steps; ++step) {
    particle.x.copy_from_host(x);
    particle.y.copy_from_host(y);
    particle.velocity_x.copy_from_host(vx);
    particle.velocity_y.copy_from_host(vy);
    model.step(view, motion, dt, nullptr, nullptr);
    const double fx = particle.contact_force_x.to_host()[0],
                 fy = particle.contact_force_y.to_host()[0];
    const double gx = particle.friction_force_x.to_host()[0],
                 gy = particle.friction_force_y.to_host()[0];
    vx[0] += dt * (fx + gx + drag_force) / mass;
    vy[0] += dt * (fy + gy - load) / mass;
    x[0] += dt * vx[0];
    y[0] += dt * vy[0];
    motion.position[0] += dt * tool_speed;
    history.velocity.push_back(vx[0]);
    history.position.push_back(x[0]);
    history.friction_x.push_back(gx);
    history.friction_y.push_back(gy);
    history.normal.push_back(std::hypot(fx, fy));
  }
  return history;
}

const double load = kappa * mass * 0.01 * dx / (dt * dt);  // puts the particle 1% of dx deep

TEST_P(ContactMechanics, DraggedAboveTheLimitSlidesAtMuN) {
  COSIM_SKIP_WITHOUT_GPU();
  const int steps = 1000;
  const double drag_force = 2 * mu * load;
  const DragHistory h = drag(backend(), load, drag_force, 0.0, steps);
  for (int k = 1; k < steps; ++k) {
    ASSERT_NEAR(h.normal[k], load, 1e-9 * load) << "step " << k;
    ASSERT_NEAR(h.friction_x[k], -mu * h.normal[k], 1e-12 * load) << "step " << k;
    ASSERT_NEAR(h.friction_y[k], 0.0, 1e-12 * load) << "step " << k;
  }
  // The first step starts from rest (trial force 0); from the second on the particle slides, so
  // v_n = (n F - (n - 1) mu N) dt / m.
  const double expected = (steps * drag_force - (steps - 1) * mu * load) * dt / mass;
  EXPECT_NEAR(h.velocity.back(), expected, 1e-9 * expected);
}

TEST_P(ContactMechanics, DraggedBelowTheLimitSticks) {
  COSIM_SKIP_WITHOUT_GPU();
  const int steps = 2000;
  const double drag_force = 0.4 * mu * load;
  const DragHistory h = drag(backend(), load, drag_force, 0.0, steps);
  // The trial force acts as a spring of stiffness m / dt^2: the particle oscillates about
  // F dt^2 / m and never slips (peak force 2 F < mu N); a slip would carry it away quadratically.
  const double stick_offset = drag_force * dt * dt / mass;
  double largest = 0, mean_friction = 0;
  for (int k = 0; k < steps; ++k) {
    largest = std::max(largest, std::abs(h.position[k]));
    ASSERT_LE(std::abs(h.friction_x[k]), mu * load) << "step " << k;
    if (k >= steps / 2) mean_friction += h.friction_x[k] / (steps / 2);
  }
  EXPECT_LE(largest, 2.5 * stick_offset);
  EXPECT_NEAR(mean_friction, -drag_force, 0.01 * drag_force);
}

TEST_P(ContactMechanics, MovingToolCarriesAPressedParticleAlong) {
  COSIM_SKIP_WITHOUT_GPU();
  const int steps = 2000;
  // The particle slips until it has caught up (after about 200 steps), then sticks.
  const double speed = 200 * mu * load * dt / mass;
  const DragHistory h = drag(backend(), load, 0.0, speed, steps);
  EXPECT_NEAR(h.friction_x[10], mu * load, 1e-12 * load);  // slipping: mu N forward
  double mean_velocity = 0;
  for (int k = steps / 2; k < steps; ++k) mean_velocity += h.velocity[k] / (steps / 2);
  EXPECT_NEAR(mean_velocity, speed, 1e-3 * speed);
}

// A face tilted by 30 degrees and a particle moving across it with a normal part too: the
// friction force must be tangential (v_s = v - (v.n) n), at mu |f_N|, against the sliding.
TEST_P(ContactMechanics, FrictionOnATiltedFaceIsTangential) {
  COSIM_SKIP_WITHOUT_GPU();
  const double c = std::cos(3.14159265358979323846 / 6), s = std::sin(3.14159265358979323846 / 6);
  auto rotate = [&](double px, double py) {
    return std::array<double, 2>{c * px - s * py, s * px + c * py};
  };
  const double l = 50 * dx;
  const auto tool = polygon({rotate(-l, -l), rotate(l, -l), rotate(l, 0), rotate(-l, 0)}, 10);
  const ContactModel model(backend(), tool, mechanical_parameters());
  const auto p = rotate(0.3 * dx, -0.05 * dx);  // inside, 0.05 dx below the tilted face
  ContactParticleArrays particle(backend(), {p[0]}, {p[1]}, {3.0}, {-1.0}, {mass}, {300});
  const ContactParticles view = particle.view();
  model.step(view, ToolMotion{}, dt, nullptr, nullptr);
  const Vec2 n{-s, c};  // the face's outward normal
  const Vec2 f{particle.friction_force_x.to_host()[0], particle.friction_force_y.to_host()[0]};
  const Vec2 fn{particle.contact_force_x.to_host()[0], particle.contact_force_y.to_host()[0]};
  const double normal_force = kappa * mass * 0.05 * dx / (dt * dt);
  const ContactPoint point = particle.contact_points.to_host()[0];
  SCOPED_TRACE("friction force (" + std::to_string(f.x) + ", " + std::to_string(f.y) +
               ") N/m, penalty force (" + std::to_string(fn.x) + ", " + std::to_string(fn.y) +
               ") N/m; contact point: segment " + std::to_string(point.segment) + ", inside " +
               std::to_string(int(point.inside)) + ", distance " +
               std::to_string(point.distance / dx) + " dx, normal (" +
               std::to_string(point.normal.x) + ", " + std::to_string(point.normal.y) + ")");
  EXPECT_NEAR(fn.x, normal_force * n.x, 1e-9 * normal_force);
  EXPECT_NEAR(fn.y, normal_force * n.y, 1e-9 * normal_force);
  EXPECT_NEAR(dot(f, n), 0.0, 1e-12 * normal_force);
  EXPECT_NEAR(norm(f), mu * normal_force, 1e-9 * normal_force);  // m v_s / dt far above mu N
  const Vec2 v_s = tangential_part({3.0, -1.0}, n);
  EXPECT_LT(dot(f, v_s), 0.0);
  EXPECT_NEAR(std::abs(cross(f, v_s)), 0.0, 1e-9 * norm(f) * norm(v_s));
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(ContactMechanics);

}  // namespace
}  // namespace cosim::contact
