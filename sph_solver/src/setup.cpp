// The initial particles of a scene: bodies on square lattices, boundary regions applied.
#include <array>
#include <cmath>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph {

namespace {

void add_particle(HostParticles& p, const Config& c, const Body& body, double x, double y) {
  p.id.push_back(std::uint32_t(p.x.size()));
  p.flags.push_back(0);
  p.x.push_back(x);
  p.y.push_back(y);
  const auto& g = body.velocity_gradient;
  p.vx.push_back(body.velocity[0] + g[0] * x + g[1] * y);
  p.vy.push_back(body.velocity[1] + g[2] * x + g[3] * y);
  p.density.push_back(c.material.density);
  p.mass.push_back(c.material.density * c.dx * c.dx);
  p.pressure.push_back(0);
  for (auto* field : {&p.sxx, &p.syy, &p.sxy, &p.szz, &p.plastic_strain, &p.plastic_work})
    field->push_back(0);
  p.temperature.push_back(body.temperature);
}

}  // namespace

// The lattice of a rectangle body: columns and rows.
std::array<double, 2> rectangle_lattice(const Body& body, double dx) {
  const double tolerance = 1e-9 * dx;
  return {std::floor((body.max[0] - body.min[0] + tolerance) / dx) + 1,
          std::floor((body.max[1] - body.min[1] + tolerance) / dx) + 1};
}

double body_particle_count(const Config& c) {
  double count = 0;
  for (const Body& body : c.bodies) {
    if (body.shape == "rectangle") {
      const auto [nx, ny] = rectangle_lattice(body, c.dx);
      count += nx * ny;
    } else {
      const double n = std::ceil(body.outer_radius / c.dx) + 1;
      count += 4 * n * n;
    }
  }
  return count;
}

HostParticles initial_particles(const Config& c) {
  if (const double count = body_particle_count(c); count > double(c.max_particles))
    throw InputError(
        "sph: the bodies hold " + count_text(count) +
        " particles, more than max_particles = " + count_text(double(c.max_particles)));
  HostParticles p;
  const double dx = c.dx;
  for (const Body& body : c.bodies) {
    if (body.shape == "rectangle") {
      const auto [columns, rows] = rectangle_lattice(body, dx);
      const long nx = long(columns), ny = long(rows);
      for (long j = 0; j < ny; ++j)
        for (long i = 0; i < nx; ++i)
          add_particle(p, c, body, body.min[0] + double(i) * dx, body.min[1] + double(j) * dx);
    } else {  // ring: the lattice points (center + (i + 1/2, j + 1/2) dx) inside the annulus
      const long n = long(std::ceil(body.outer_radius / dx)) + 1;
      for (long j = -n; j < n; ++j)
        for (long i = -n; i < n; ++i) {
          const double rx = (double(i) + 0.5) * dx, ry = (double(j) + 0.5) * dx;
          const double r = std::hypot(rx, ry);
          if (r >= body.inner_radius && r <= body.outer_radius)
            add_particle(p, c, body, body.center[0] + rx, body.center[1] + ry);
        }
    }
  }
  if (p.size() == 0) throw InputError("sph: the scene's bodies hold no particle (dx too large?)");
  if (p.size() >= (std::size_t(1) << 31)) throw InputError("sph: too many particles");
  for (const Boundary& b : c.boundaries)
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!b.region.contains(p.x[i], p.y[i])) continue;
      if (b.prescribe_velocity) p.flags[i] |= prescribed_velocity_flag;
      if (b.temperature) {
        p.flags[i] |= fixed_temperature_flag;
        p.temperature[i] = *b.temperature;
      }
    }
  return p;
}

}  // namespace cosim::sph
