// The window scheme against scripted partners: the order of windows, sends and answers of each
// scheme, which tool temperatures each window is computed with, and a partner that answers the
// wrong window.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/coupling/window_scheme.hpp"

namespace cosim::coupling {
namespace {

// A scripted tool: answers window k with boundary temperature 1000 + k (a value that names the
// window it answers), or, when `wrong_answer_at` is reached, an answer to another window. The
// events go into a shared script.
struct ScriptedTool : ToolLink {
  std::vector<std::string>& script;
  std::vector<std::uint64_t> waiting;  // sent, not yet answered
  std::int64_t wrong_answer_at = -1;
  explicit ScriptedTool(std::vector<std::string>& s) : script(s) {}
  void send_window(const WorkpieceToTool& loads) override {
    script.push_back("send " + std::to_string(loads.window_index));
    waiting.push_back(loads.window_index);
  }
  ToolToWorkpiece receive_window_result() override {
    if (waiting.empty()) throw InternalError("the scheme waits for an answer to nothing sent");
    ToolToWorkpiece result;
    result.window_index = waiting.front();
    waiting.erase(waiting.begin());
    if (std::int64_t(result.window_index) == wrong_answer_at) result.window_index += 7;
    result.boundary_temperature = {1000.0 + double(result.window_index)};
    script.push_back("answer " + std::to_string(result.window_index));
    return result;
  }
};

// A scripted workpiece: each window records the tool temperature it was computed with.
struct ScriptedWorkpiece : WorkpieceWindows {
  std::vector<std::string>& script;
  double tool_temperature = 300;  // the initial tool temperature
  std::vector<double> used;       // per window: the tool temperature it was computed with
  explicit ScriptedWorkpiece(std::vector<std::string>& s) : script(s) {}
  WorkpieceToTool advance(std::int64_t k) override {
    script.push_back("advance " + std::to_string(k));
    used.push_back(tool_temperature);
    WorkpieceToTool loads;
    loads.window_index = std::uint64_t(k);
    return loads;
  }
  void take_result(std::int64_t k, const ToolToWorkpiece& result) override {
    script.push_back("take " + std::to_string(k));
    tool_temperature = result.boundary_temperature.at(0);
  }
  void complete(std::int64_t k, double wait_s) override {
    EXPECT_GE(wait_s, 0.0);
    script.push_back("complete " + std::to_string(k));
  }
};

std::vector<std::string> expected(std::initializer_list<const char*> lines) {
  return std::vector<std::string>(lines.begin(), lines.end());
}

TEST(WindowScheme, SerialComputesEachWindowWithTheLastAnswer) {
  for (const Scheme scheme : {Scheme::serial_explicit, Scheme::subcycling}) {
    std::vector<std::string> script;
    ScriptedTool tool(script);
    ScriptedWorkpiece workpiece(script);
    run_workpiece_windows(scheme, 3, workpiece, tool);
    EXPECT_EQ(script, expected({"advance 0", "send 0", "answer 0", "take 0", "complete 0",
                                "advance 1", "send 1", "answer 1", "take 1", "complete 1",
                                "advance 2", "send 2", "answer 2", "take 2", "complete 2"}))
        << to_string(scheme);
    // Window k is computed with the answer to window k - 1 (the initial temperature for 0).
    EXPECT_EQ(workpiece.used, (std::vector<double>{300, 1000, 1001})) << to_string(scheme);
  }
}

TEST(WindowScheme, ParallelComputesWindowKWhileTheToolSolvesWindowKMinusOne) {
  std::vector<std::string> script;
  ScriptedTool tool(script);
  ScriptedWorkpiece workpiece(script);
  run_workpiece_windows(Scheme::parallel_explicit, 4, workpiece, tool);
  EXPECT_EQ(script, expected({"advance 0", "send 0",                                         //
                              "advance 1", "answer 0", "take 0",    "send 1", "complete 0",  //
                              "advance 2", "answer 1", "take 1",    "send 2", "complete 1",  //
                              "advance 3", "answer 2", "take 2",    "send 3", "complete 2",  //
                              "answer 3",  "take 3",   "complete 3"}));
  // One window of lag: window k uses the answer to window k - 2.
  EXPECT_EQ(workpiece.used, (std::vector<double>{300, 300, 1000, 1001}));
}

TEST(WindowScheme, OneWindowAndNoWindow) {
  for (const Scheme scheme :
       {Scheme::serial_explicit, Scheme::parallel_explicit, Scheme::subcycling}) {
    std::vector<std::string> script;
    ScriptedTool tool(script);
    ScriptedWorkpiece workpiece(script);
    run_workpiece_windows(scheme, 1, workpiece, tool);
    EXPECT_EQ(script.back(), "complete 0") << to_string(scheme);
    EXPECT_EQ(script.size(), 5u) << to_string(scheme);
    script.clear();
    run_workpiece_windows(scheme, 0, workpiece, tool);
    EXPECT_TRUE(script.empty()) << to_string(scheme);
  }
}

TEST(WindowScheme, AnAnswerToAnotherWindowIsThePartnersFault) {
  for (const Scheme scheme : {Scheme::serial_explicit, Scheme::parallel_explicit}) {
    std::vector<std::string> script;
    ScriptedTool tool(script);
    tool.wrong_answer_at = 1;
    ScriptedWorkpiece workpiece(script);
    try {
      run_workpiece_windows(scheme, 3, workpiece, tool);
      ADD_FAILURE() << "no PartnerError (" << to_string(scheme) << ")";
    } catch (const PartnerError& error) {
      EXPECT_NE(std::string(error.what()).find("answered window 8 while window 1"),
                std::string::npos)
          << error.what();
    }
    // Nothing after the bad answer: window 1 is neither taken nor completed.
    for (const std::string& line : script) {
      EXPECT_NE(line, "take 1") << to_string(scheme);
      EXPECT_NE(line, "complete 1") << to_string(scheme);
    }
  }
}

TEST(WindowScheme, NamesRoundTrip) {
  for (const Scheme scheme :
       {Scheme::serial_explicit, Scheme::parallel_explicit, Scheme::subcycling})
    EXPECT_EQ(scheme_from_string(to_string(scheme)), scheme);
  EXPECT_FALSE(scheme_from_string("implicit").has_value());
}

// The tool side: answers in order, a checkpoint in between, the finish; a window out of order is
// the partner's fault.
struct ScriptedWorkpieceLink : WorkpieceLink {
  std::vector<ToolEvent> events;
  std::vector<std::uint64_t> answered;
  int checkpoints_confirmed = 0;
  ToolEvent receive() override {
    if (events.empty()) throw InternalError("the tool side reads past the finish");
    ToolEvent e = events.front();
    events.erase(events.begin());
    return e;
  }
  void send_window_result(const ToolToWorkpiece& result) override {
    answered.push_back(result.window_index);
  }
  void confirm_checkpoint() override { ++checkpoints_confirmed; }
};

struct CountingTool : ToolWindows {
  std::vector<std::uint64_t> solved;
  int checkpoints = 0;
  ToolToWorkpiece answer(const WorkpieceToTool& window) override {
    solved.push_back(window.window_index);
    return {};
  }
  void checkpoint() override { ++checkpoints; }
};

ToolEvent finish_event() {
  ToolEvent e;
  e.kind = ToolEvent::Kind::finish;
  return e;
}

ToolEvent window_event(std::uint64_t k) {
  ToolEvent e;
  e.kind = ToolEvent::Kind::window;
  e.window.window_index = k;
  return e;
}

TEST(ToolWindows, AnswersEachWindowInOrderUntilTheFinish) {
  ScriptedWorkpieceLink link;
  ToolEvent checkpoint;
  checkpoint.kind = ToolEvent::Kind::checkpoint;
  link.events = {window_event(0), window_event(1), checkpoint, window_event(2), finish_event()};
  CountingTool tool;
  EXPECT_EQ(run_tool_windows(link, tool), 3u);
  EXPECT_EQ(tool.solved, (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_EQ(link.answered, (std::vector<std::uint64_t>{0, 1, 2}));  // each answer names its window
  EXPECT_EQ(tool.checkpoints, 1);
  EXPECT_EQ(link.checkpoints_confirmed, 1);
}

TEST(ToolWindows, AWindowOutOfOrderIsThePartnersFault) {
  ScriptedWorkpieceLink link;
  link.events = {window_event(0), window_event(2), finish_event()};
  CountingTool tool;
  EXPECT_THROW(run_tool_windows(link, tool), PartnerError);
  EXPECT_EQ(tool.solved, (std::vector<std::uint64_t>{0}));  // window 2 was not solved
}

}  // namespace
}  // namespace cosim::coupling
