// The maximum principle as a runtime guard of the tool partner: heat conduction with no heat
// source cannot take a temperature outside the range of the temperatures that drive it.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "cosim/coupling/interface_data.hpp"

namespace cosim::fem {

// The driving temperatures: the tool's initial temperature, the Dirichlet value, and those of the
// particles in contact, known from each window's message alone (at a segment end a, F_a / (H_aa +
// H_ab) = sum hc l_p phi_a T_p / sum hc l_p phi_a is a weighted mean of its particles'
// temperatures). Friction heat is a source: from the first window that brings any, the upper
// bound no longer holds (the lower one still does: the source only adds heat).
class TemperatureBounds {
 public:
  // Slack beyond the range, as a share of the spread of all temperatures (the range and the
  // tool's own; at least minimum_slack): the discrete maximum principle holds for backward Euler
  // with lumped capacity on non-obtuse meshes only; a consistent capacity and Crank-Nicolson dip
  // or overshoot a little near a sudden contact or a local source, a wrong answer only beyond
  // this (the ringing Crank-Nicolson of a stiff contact went 77% of the range beyond it).
  static constexpr double relative_slack = 0.05;
  static constexpr double minimum_slack = 1e-6;  // [K]

  TemperatureBounds(double initial_temperature, std::optional<double> dirichlet_temperature);
  // Widens the range by the window's particle temperatures; notes a friction-heat source.
  void add_window(const coupling::WorkpieceToTool& window);
  // NumericalError (exit 4) naming the window, the node, its temperature and the bounds when a
  // temperature [K] lies outside them.
  void check(std::uint64_t window, const std::vector<double>& temperature) const;

  double lowest() const noexcept { return lowest_; }
  double highest() const noexcept { return highest_; }
  bool heated() const noexcept { return heated_; }  // a friction-heat source seen

 private:
  double lowest_, highest_;
  bool heated_ = false;
};

}  // namespace cosim::fem
