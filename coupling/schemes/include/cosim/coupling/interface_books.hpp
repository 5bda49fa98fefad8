// The interface's energy books of a coupled run, as the workpiece side keeps them: what the
// particles gave the tool per window, what the tool booked in its answers, what the conservative
// scheme gives back (docs/coupling.md, "Energy accounting").
#pragma once

#include <cstdint>
#include <vector>

#include "cosim/coupling/interface_data.hpp"

namespace cosim::coupling {

struct InterfaceBooks {
  double heat_out_of_workpiece = 0;  // [J/m] conduction, as the particles computed it
  double friction_heat_to_tool = 0;  // [J/m] the tool's share of the friction heat
  double heat_into_tool = 0;         // [J/m] what the tool booked in its answers
  double heat_returned = 0;          // [J/m] what the conservative scheme gave back
  double tool_change = 0;            // [J/m] the tool's internal energy less its initial
  double tool_dirichlet_loss = 0;    // [J/m] heat_into_tool less tool_change (Dirichlet faces)

  // Window k's message, as sent (windows in order from 0).
  void window_sent(std::int64_t k, const WorkpieceToTool& loads);
  // The tool's answer to window k (after window_sent(k)).
  void result_taken(std::int64_t k, const ToolToWorkpiece& result);
  // The heat the workpiece gave in the answered windows that the tool did not book, less what
  // was given back already (returned: the total given back so far) [J/m]: the conservative
  // scheme's defect to give back next.
  double defect(double returned) const;
  // Given by the workpiece (all windows sent) less returned less booked by the tool [J/m].
  double book_difference() const;

 private:
  std::vector<double> given_by_window_;  // [J/m] heat out + friction heat to the tool, per window
  double given_answered_ = 0;            // [J/m] the same over the answered windows
  double tool_initial_ = 0;              // [J/m] the tool's internal energy at t = 0
  bool have_tool_energy_ = false;
};

}  // namespace cosim::coupling
