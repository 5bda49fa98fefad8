// The tool partner's maximum-principle guard (temperature_bounds.hpp).
#include "cosim/fem/temperature_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::fem {

TemperatureBounds::TemperatureBounds(double initial_temperature,
                                     std::optional<double> dirichlet_temperature)
    : lowest_(initial_temperature), highest_(initial_temperature) {
  if (dirichlet_temperature) {
    lowest_ = std::min(lowest_, *dirichlet_temperature);
    highest_ = std::max(highest_, *dirichlet_temperature);
  }
}

void TemperatureBounds::add_window(const coupling::WorkpieceToTool& w) {
  const std::size_t n = w.contact_matrix_aa.size();
  for (std::size_t s = 0; s < n; ++s) {
    // Node a's and node b's weighted means of the particle temperatures (where they conduct).
    const double weight_a = w.contact_matrix_aa[s] + w.contact_matrix_ab[s];
    const double weight_b = w.contact_matrix_bb[s] + w.contact_matrix_ab[s];
    if (weight_a > 0) {
      const double t = w.weighted_temperature_a[s] / weight_a;
      lowest_ = std::min(lowest_, t);
      highest_ = std::max(highest_, t);
    }
    if (weight_b > 0) {
      const double t = w.weighted_temperature_b[s] / weight_b;
      lowest_ = std::min(lowest_, t);
      highest_ = std::max(highest_, t);
    }
    if (w.friction_heat_a[s] != 0 || w.friction_heat_b[s] != 0) heated_ = true;
  }
}

void TemperatureBounds::check(std::uint64_t window, const std::vector<double>& temperature) const {
  if (temperature.empty()) return;
  const auto [coolest, hottest] = std::minmax_element(temperature.begin(), temperature.end());
  const double spread = std::max(highest_, *hottest) - std::min(lowest_, *coolest);
  const double slack = std::max(minimum_slack, relative_slack * spread);
  for (std::size_t i = 0; i < temperature.size(); ++i) {
    const double t = temperature[i];
    const bool below = t < lowest_ - slack, above = !heated_ && t > highest_ + slack;
    if (!below && !above) continue;
    throw NumericalError(
        "tool temperature at node " + std::to_string(i) + " after window " +
        std::to_string(window) + " is " + with_unit(t, "K") + ", outside the range " +
        with_unit(lowest_, "K") + " .. " + with_unit(highest_, "K") +
        " of the temperatures that drive it (initial, Dirichlet, the particles in contact; no " +
        (heated_ ? "heat sink" : "heat source") + ") by more than " + with_unit(slack, "K") +
        ": a numerical failure of the time integration (the maximum principle); try "
        "fem.scheme = \"backward_euler\", a shorter fem.time_step or shorter windows");
  }
}

}  // namespace cosim::fem
