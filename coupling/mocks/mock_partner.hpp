// Mocked coupling partners, usable as executables (mock_fem, mock_sph) and as in-process test
// doubles: a mock tool that serves a ring boundary and answers each window by a known formula of
// the received data, and a mock workpiece that sends prescribed loads and checks every reply.
// Either can be told to misbehave in one of the ways the protocol must survive.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cosim/coupling/channel.hpp"
#include "cosim/coupling/interface_data.hpp"

namespace CLI {
class App;
}

namespace cosim::coupling::mock {

enum class Misbehaviour {
  none,
  wrong_version,       // Hello with protocol major + 1
  wrong_scene_hash,    // Hello with scene hash + 1
  wrong_role,          // Hello claiming the partner's role
  silence,             // at window `at`: sends nothing more, keeps the connection open
  slow,                // at window `at`: waits `delay` seconds, then goes on normally
  die,                 // at window `at`: kills itself with SIGKILL
  truncated,           // at window `at`: sends the first half of the message
  corrupt,             // at window `at`: the root offset overwritten (garbage structure)
  bad_identifier,      // at window `at`: file identifier "XXXX"
  wrong_length,        // at window `at`: one array one element short
  nan,                 // at window `at`: one value NaN
  skip_window,         // at window `at`: window index at + 1
  wrong_kind,          // at window `at`: a Hello instead of the window message
  clockwise_interface  // the tool: its boundary sent clockwise (a geometry the contact refuses)
};
Misbehaviour parse_misbehaviour(const std::string& name);  // throws InputError
const char* misbehaviour_names();                          // for --help

struct MockOptions {
  ChannelOptions channel;
  std::uint64_t scene_hash = 0x5ce7e5ce7e5ce7e5ULL;
  std::size_t nodes = 2000;            // boundary nodes (= segments, a closed ring)
  std::uint64_t windows = 100;         // mock workpiece: windows to run
  double window_length = 1e-5;         // [s]
  std::uint64_t checkpoint_every = 0;  // mock workpiece: checkpoint request every k windows
  double step_delay = 0;               // [s] mock workpiece: pause per window (simulated work)
  Misbehaviour misbehave = Misbehaviour::none;
  std::uint64_t at = 3;  // window index of the misbehaviour
  double delay = 1.0;    // [s] for `slow`
  std::string out;       // mock workpiece: folder for windows.csv ("" none)
};

// What the command line says about the channel; it overrides the scene's [coupling.channel].
struct ChannelCommandLine {
  std::string endpoint, scene_file, curve_secret_key_file, curve_partner_public_key_file, backend;
  std::vector<std::string> overrides;  // --set KEY=VALUE, applied to the scene before hashing
  bool bind = false, connect = false;
  double connect_deadline = 0, receive_deadline = 0, heartbeat_interval = 0,
         heartbeat_timeout = 0;  // [s]; 0: not given
};
// Adds the command-line options of a mock (endpoint, role, deadlines, CURVE, misbehaviour...).
void add_command_line(CLI::App& app, MockOptions& options, ChannelCommandLine& channel);
// Completes the options after parsing: endpoint or scene's [coupling.channel], role, hash.
void finish_command_line(MockOptions& options, const ChannelCommandLine& channel,
                         ChannelRole default_role);

// The prescribed data, shared by both mocks so each can check what the other sent.
InterfaceDefinition ring_interface(std::size_t nodes);
WorkpieceToTool prescribed_loads(std::uint64_t window, std::size_t segments, double window_length);
// The mock tool's answer: a known formula of every field of the loads it received.
ToolToWorkpiece tool_answer(const WorkpieceToTool& loads, const InterfaceDefinition& boundary);

// Run a whole session; return the exit code (0 success). Errors are thrown as cosim::Error.
int run_mock_tool(const MockOptions& options);
int run_mock_workpiece(const MockOptions& options);

// The whole main() of mock_fem (tool = true) or mock_sph: command line, logging, session, exit
// code (kept here so that CLI11 is compiled once).
int mock_main(int argc, char** argv, bool tool);

}  // namespace cosim::coupling::mock
