// The coupling window scheme as a unit (docs/coupling.md): the order in which the workpiece side
// computes its windows, hands them to the tool and takes the tool's answers (serial explicit,
// parallel explicit, sub-cycling), and the tool side's answer to each window; behind small
// interfaces, so that it is tested against scripted partners without either solver.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "cosim/coupling/interface_data.hpp"

namespace cosim::coupling {

// serial_explicit: window k is computed with the tool temperatures of window k - 1's answer, and
// the workpiece waits for the tool after each window. parallel_explicit: window k uses those of
// window k - 2, and the tool solves window k - 1 while the workpiece computes window k (one
// window of lag, the channel hidden). subcycling: the serial order with one FEM step a window.
enum class Scheme { serial_explicit, parallel_explicit, subcycling };
const char* to_string(Scheme scheme);
std::optional<Scheme> scheme_from_string(std::string_view name);

// What the scheme asks of the workpiece side.
class WorkpieceWindows {
 public:
  virtual ~WorkpieceWindows() = default;
  // Computes window k with the tool temperatures last taken; returns its message to the tool.
  virtual WorkpieceToTool advance(std::int64_t k) = 0;
  // The tool's answer to window k (its boundary temperatures for the windows computed next).
  virtual void take_result(std::int64_t k, const ToolToWorkpiece& result) = 0;
  // Window k is sent and answered; wait_s [s]: the time spent waiting on the tool for it.
  virtual void complete(std::int64_t k, double wait_s) = 0;
};

// The tool as the workpiece side's scheme sees it (the channel, a rigid tool, a test script).
class ToolLink {
 public:
  virtual ~ToolLink() = default;
  virtual void send_window(const WorkpieceToTool& loads) = 0;
  virtual ToolToWorkpiece receive_window_result() = 0;
};

// Runs windows 0 .. windows - 1 in the scheme's order:
//   serial, subcycling: advance k, send k, receive and take k's answer, complete k;
//   parallel: advance k, receive and take k - 1's answer, send k, complete k - 1; at the end,
//   receive, take and complete the last.
// An answer for another window than the one awaited is a PartnerError. Returns the total wait on
// the tool [s] (send and receive).
double run_workpiece_windows(Scheme scheme, std::int64_t windows, WorkpieceWindows& workpiece,
                             ToolLink& tool);

// What the tool side's partner run asks of its solver: the answer to one window.
class ToolWindows {
 public:
  virtual ~ToolWindows() = default;
  virtual ToolToWorkpiece answer(const WorkpieceToTool& window) = 0;
  // A checkpoint asked for by the workpiece (the state written; no restart files yet).
  virtual void checkpoint() = 0;
};

// The workpiece as the tool side sees it (the channel's ToolSession, a test script).
class WorkpieceLink {
 public:
  virtual ~WorkpieceLink() = default;
  virtual ToolEvent receive() = 0;  // the next window, checkpoint or finish
  virtual void send_window_result(const ToolToWorkpiece& result) = 0;
  virtual void confirm_checkpoint() = 0;
};

// Answers windows until the workpiece finishes: each window's answer carries its index, and
// windows must come in order 0, 1, 2, ... (else a PartnerError). Returns the windows answered.
std::uint64_t run_tool_windows(WorkpieceLink& workpiece, ToolWindows& tool);

}  // namespace cosim::coupling
