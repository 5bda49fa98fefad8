// The coupling window scheme (window_scheme.hpp): the workpiece side's order of windows,
// exchanges and answers, and the tool side's answers.
#include "cosim/coupling/window_scheme.hpp"

#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/wall_clock.hpp"

namespace cosim::coupling {

namespace {

// The answer must be to window k.
void expect_answer_to(std::int64_t k, const ToolToWorkpiece& result) {
  if (result.window_index != std::uint64_t(k))
    throw PartnerError("the tool answered window " + std::to_string(result.window_index) +
                       " while window " + std::to_string(k) + " was awaited");
}

}  // namespace

const char* to_string(Scheme scheme) {
  switch (scheme) {
    case Scheme::serial_explicit:
      return "serial_explicit";
    case Scheme::parallel_explicit:
      return "parallel_explicit";
    case Scheme::subcycling:
      return "subcycling";
  }
  return "?";
}

std::optional<Scheme> scheme_from_string(std::string_view name) {
  for (Scheme s : {Scheme::serial_explicit, Scheme::parallel_explicit, Scheme::subcycling})
    if (name == to_string(s)) return s;
  return std::nullopt;
}

double run_workpiece_windows(Scheme scheme, std::int64_t windows, WorkpieceWindows& workpiece,
                             ToolLink& tool) {
  double total_wait = 0;
  auto receive = [&](std::int64_t k) {
    const ToolToWorkpiece result = tool.receive_window_result();
    expect_answer_to(k, result);
    workpiece.take_result(k, result);
  };
  if (scheme != Scheme::parallel_explicit) {
    for (std::int64_t k = 0; k < windows; ++k) {
      throw_if_stop_requested(("before window " + std::to_string(k)).c_str());
      const WorkpieceToTool loads = workpiece.advance(k);
      const auto start = WallClock::now();
      tool.send_window(loads);
      receive(k);
      const double wait = seconds_since(start);
      total_wait += wait;
      workpiece.complete(k, wait);
    }
    return total_wait;
  }
  // Parallel: window k is computed while the tool solves window k - 1.
  for (std::int64_t k = 0; k < windows; ++k) {
    throw_if_stop_requested(("before window " + std::to_string(k)).c_str());
    const WorkpieceToTool loads = workpiece.advance(k);
    const auto start = WallClock::now();
    if (k > 0) receive(k - 1);
    tool.send_window(loads);
    const double wait = seconds_since(start);
    total_wait += wait;
    if (k > 0) workpiece.complete(k - 1, wait);
  }
  if (windows > 0) {
    const auto start = WallClock::now();
    receive(windows - 1);
    const double wait = seconds_since(start);
    total_wait += wait;
    workpiece.complete(windows - 1, wait);
  }
  return total_wait;
}

std::uint64_t run_tool_windows(WorkpieceLink& workpiece, ToolWindows& tool) {
  std::uint64_t answered = 0;
  for (;;) {
    const ToolEvent event = workpiece.receive();
    if (event.kind == ToolEvent::Kind::finish) return answered;
    if (event.kind == ToolEvent::Kind::checkpoint) {
      tool.checkpoint();
      workpiece.confirm_checkpoint();
      continue;
    }
    throw_if_stop_requested(("before answering window " + std::to_string(answered)).c_str());
    if (event.window.window_index != answered)
      throw PartnerError("window " + std::to_string(event.window.window_index) +
                         " came where window " + std::to_string(answered) + " was due");
    ToolToWorkpiece result = tool.answer(event.window);
    result.window_index = event.window.window_index;
    workpiece.send_window_result(result);
    ++answered;
  }
}

}  // namespace cosim::coupling
