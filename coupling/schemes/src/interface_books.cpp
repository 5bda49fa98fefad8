// The interface's energy books of a coupled run (interface_books.hpp).
#include "cosim/coupling/interface_books.hpp"

#include <string>

#include "cosim/core/errors.hpp"

namespace cosim::coupling {

void InterfaceBooks::window_sent(std::int64_t k, const WorkpieceToTool& loads) {
  if (k != std::int64_t(given_by_window_.size()))
    throw InternalError("interface books: window " + std::to_string(k) + " sent after " +
                        std::to_string(given_by_window_.size()) + " windows");
  heat_out_of_workpiece += loads.heat_out_of_workpiece;
  friction_heat_to_tool += loads.friction_heat_to_tool;
  given_by_window_.push_back(loads.heat_out_of_workpiece + loads.friction_heat_to_tool);
}

void InterfaceBooks::result_taken(std::int64_t k, const ToolToWorkpiece& result) {
  if (k < 0 || k >= std::int64_t(given_by_window_.size()))
    throw InternalError("interface books: the answer to window " + std::to_string(k) +
                        " before the window was sent");
  if (!have_tool_energy_) {  // the tool's energy before its first window
    tool_initial_ = result.tool_internal_energy - result.heat_into_tool;
    have_tool_energy_ = true;
  }
  heat_into_tool += result.heat_into_tool;
  given_answered_ += given_by_window_[std::size_t(k)];
  tool_change = result.tool_internal_energy - tool_initial_;
  tool_dirichlet_loss = heat_into_tool - tool_change;
}

double InterfaceBooks::defect(double returned) const {
  return given_answered_ - returned - heat_into_tool;
}

double InterfaceBooks::book_difference() const {
  return heat_out_of_workpiece + friction_heat_to_tool - heat_returned - heat_into_tool;
}

}  // namespace cosim::coupling
