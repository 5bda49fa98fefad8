// The coupling protocol as two sessions, one per side: ToolSession (the FEM partner) and
// WorkpieceSession (the SPH partner). Each owns the channel, runs the handshake, and enforces the
// message order of docs/protocol.md; any breach throws a cosim::PartnerError (exit code 3).
//
// Tool side:                                  Workpiece side:
//   ToolSession tool(options, me);              WorkpieceSession wp(options, me);
//   tool.handshake();                           wp.handshake();
//   tool.send_interface(definition);            auto definition = wp.receive_interface();
//   for (;;) {                                  for (k = 0; k < n; ++k) {
//     auto event = tool.receive_window();         wp.send_window(loads_k);
//     if (event.kind == finish) break;            auto temperatures = wp.receive_window_result();
//     if (event.kind == checkpoint) {...          }
//        tool.confirm_checkpoint(); continue; }  wp.request_checkpoint(); // optional, between
//        windows
//     ... advance the tool by event.window ...   wp.finish();
//     tool.send_window_result(result);
//   }
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cosim/coupling/channel.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/coupling/protocol_errors.hpp"

namespace cosim::coupling {

// The protocol version this build speaks. Major: incompatible change (refused); minor: fields
// appended (accepted both ways, a newer side must not rely on the older side's missing fields).
inline constexpr std::uint16_t protocol_major = 1;
inline constexpr std::uint16_t protocol_minor = 0;

enum class SolverRole : std::uint8_t { workpiece = 1, tool = 2 };
const char* to_string(SolverRole role) noexcept;

// What one side says about itself in the handshake.
struct SolverIdentity {
  std::uint16_t major = protocol_major;
  std::uint16_t minor = protocol_minor;
  std::string solver_name;     // "fem_solver", "mock_fem", ...
  std::string solver_version;  // free text, e.g. "0.1.0"
  SolverRole role = SolverRole::tool;
  std::uint64_t scene_hash = 0;           // cosim::Scene::canonical_hash()
  std::string units = "SI";               // must be "SI" on both sides
  std::vector<std::string> capabilities;  // informative, e.g. "serial-explicit", "checkpoint"
};

// A control message between windows.
enum class ControlKind : std::uint8_t { checkpoint = 1, finish = 2, abort = 3 };
struct Control {
  ControlKind kind = ControlKind::finish;
  std::uint64_t window_index = 0;  // the next window (checkpoint: state after window_index - 1)
  std::string reason;              // abort: why
};

// ToolEvent, what the tool side receives between its windows: interface_data.hpp.

class ToolSession {
 public:
  ToolSession(ChannelOptions options, SolverIdentity self);  // opens the channel
  ~ToolSession();
  ToolSession(const ToolSession&) = delete;
  ToolSession& operator=(const ToolSession&) = delete;

  // Exchanges Hello messages; throws ProtocolError naming the first field that differs
  // (version major, role, scene hash, units). Returns the partner's identity.
  SolverIdentity handshake();
  // Sends the tool boundary (checked first: ids, indices, finite values). Once, after handshake.
  void send_interface(const InterfaceDefinition& definition);
  // Waits (receive deadline) for the next window's loads, or a checkpoint / finish request.
  // An abort from the partner throws PartnerAborted; finish is acknowledged here.
  ToolEvent receive_window();
  // Answers the window just received; result.window_index must be that window's index and
  // boundary_temperature must have one value per boundary node.
  void send_window_result(const ToolToWorkpiece& result);
  // Tells the partner the checkpoint it asked for is written.
  void confirm_checkpoint();
  // Best effort: tells the partner why we stop (never throws). Call before exiting on an error.
  void abort(const std::string& reason) noexcept;

  const InterfaceDefinition& interface_definition() const;
  // For mocks and tests only: the raw channel, to send messages that bypass every check, and
  // a way to say that the partner's abort was already read from it (nothing more is sent).
  Channel& channel();
  void partner_aborted_on_raw_channel() noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class WorkpieceSession {
 public:
  WorkpieceSession(ChannelOptions options, SolverIdentity self);
  ~WorkpieceSession();
  WorkpieceSession(const WorkpieceSession&) = delete;
  WorkpieceSession& operator=(const WorkpieceSession&) = delete;

  SolverIdentity handshake();
  // Waits for the tool boundary (after handshake), verified and checked.
  InterfaceDefinition receive_interface();
  // Sends window `loads.window_index` (must be the next one; arrays sized by the segment count).
  void send_window(const WorkpieceToTool& loads);
  // Waits for the tool's answer to the window just sent.
  ToolToWorkpiece receive_window_result();
  // Between windows: asks the tool to write a checkpoint and waits until it has.
  void request_checkpoint();
  // Ends the run: sends finish and waits for the acknowledgement.
  void finish();
  void abort(const std::string& reason) noexcept;
  // For mocks and tests only: the raw channel, to send messages that bypass every check, and
  // a way to say that the partner's abort was already read from it (nothing more is sent).
  Channel& channel();
  void partner_aborted_on_raw_channel() noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace cosim::coupling
