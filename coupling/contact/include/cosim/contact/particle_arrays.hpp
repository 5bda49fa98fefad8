// Owning arrays of the particle fields the contact step reads and writes, on one backend: for
// tests, benchmarks and mock partners (the SPH solver hands over pointers into its own arrays).
#pragma once

#include <cstddef>
#include <vector>

#include "cosim/contact/contact_model.hpp"
#include "cosim/core/device_array.hpp"

namespace cosim::contact {

struct ContactParticleArrays {
  DeviceArray<double> x, y, velocity_x, velocity_y, mass, temperature;
  DeviceArray<double> friction_force_x, friction_force_y;
  DeviceArray<double> contact_force_x, contact_force_y, contact_heat_rate;
  DeviceArray<ContactPoint> contact_points;

  // Copies the host fields in; the friction history starts at zero.
  ContactParticleArrays(const Backend& backend, const std::vector<double>& x_host,
                        const std::vector<double>& y_host, const std::vector<double>& vx,
                        const std::vector<double>& vy, const std::vector<double>& mass_host,
                        const std::vector<double>& temperature_host)
      : x(backend, std::span<const double>(x_host)),
        y(backend, std::span<const double>(y_host)),
        velocity_x(backend, std::span<const double>(vx)),
        velocity_y(backend, std::span<const double>(vy)),
        mass(backend, std::span<const double>(mass_host)),
        temperature(backend, std::span<const double>(temperature_host)),
        friction_force_x(backend, x_host.size()),
        friction_force_y(backend, x_host.size()),
        contact_force_x(backend, x_host.size()),
        contact_force_y(backend, x_host.size()),
        contact_heat_rate(backend, x_host.size()),
        contact_points(backend, x_host.size()) {
    friction_force_x.set_zero();
    friction_force_y.set_zero();
  }

  ContactParticles view(bool with_contact_points = true) {
    ContactParticles p;
    p.count = x.size();
    p.x = x.data();
    p.y = y.data();
    p.velocity_x = velocity_x.data();
    p.velocity_y = velocity_y.data();
    p.mass = mass.data();
    p.temperature = temperature.data();
    p.friction_force_x = friction_force_x.data();
    p.friction_force_y = friction_force_y.data();
    p.contact_force_x = contact_force_x.data();
    p.contact_force_y = contact_force_y.data();
    p.contact_heat_rate = contact_heat_rate.data();
    p.contact_points = with_contact_points ? contact_points.data() : nullptr;
    return p;
  }
};

}  // namespace cosim::contact
