// The two sides of the coupling protocol: handshake checks, message order (the state machine of
// docs/protocol.md), and the rule that a breach is answered with an abort and a typed error.
#include "cosim/coupling/session.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/coupling/wire_codec.hpp"

namespace cosim::coupling {
namespace {

using std::chrono::milliseconds;

std::string hex(std::uint64_t value) {
  char text[24];
  std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(value));
  return text;
}

// Both sides refuse a partner that differs in any of these, naming the first field that does.
void check_partner(const SolverIdentity& self, const SolverIdentity& partner) {
  const std::string who = "partner " + partner.solver_name + " " + partner.solver_version;
  if (partner.major != self.major)
    throw ProtocolError("hello.protocol_major",
                        std::to_string(self.major) + " (this side speaks " +
                            std::to_string(self.major) + "." + std::to_string(self.minor) + ")",
                        std::to_string(partner.major) + "." + std::to_string(partner.minor), who);
  const SolverRole wanted =
      self.role == SolverRole::tool ? SolverRole::workpiece : SolverRole::tool;
  if (partner.role != wanted)
    throw ProtocolError("hello.role", to_string(wanted), to_string(partner.role), who);
  if (partner.units != "SI")
    throw ProtocolError("hello.units", "\"SI\"", "\"" + partner.units + "\"", who);
  if (partner.scene_hash != self.scene_hash)
    throw ProtocolError("hello.scene_hash", hex(self.scene_hash), hex(partner.scene_hash),
                        who + "; both sides must run the same scene file and overrides");
}

enum class Phase { fresh, greeted, ready, window_open, checkpoint_open, finished };

// What both sides share: the channel, the codec, the partner's identity and the interface size.
struct SessionCore {
  Channel channel;
  Encoder encoder;
  DecodedMessage decoded;
  SolverIdentity self, partner;
  InterfaceSize size;
  Phase phase = Phase::fresh;
  std::uint64_t next_window = 0;
  bool abort_sent = false;

  SessionCore(ChannelOptions options, SolverIdentity identity)
      : channel(std::move(options)), self(std::move(identity)) {}

  void require_phase(Phase wanted, const char* call) const {
    if (phase != wanted)
      throw InternalError(std::string("coupling session: ") + call +
                          " called out of order (see docs/protocol.md for the sequence)");
  }

  void send_abort(const std::string& reason) noexcept {
    if (abort_sent || phase == Phase::finished) return;
    abort_sent = true;
    try {
      const auto bytes = encoder.control({ControlKind::abort, next_window, reason});
      if (channel.try_send(bytes, milliseconds(200)))
        channel.drain_until_partner_leaves(milliseconds(500));
    } catch (...) {
    }
  }

  // Tells the partner why, then throws.
  [[noreturn]] void reject(const ProtocolError& error) {
    send_abort(error.what());
    throw error;
  }

  // Receives and decodes one message; an abort from the partner becomes PartnerAborted.
  const DecodedMessage& receive(milliseconds deadline, const std::string& waiting_for) {
    std::span<const std::byte> bytes;
    try {
      bytes = channel.receive(deadline, waiting_for);
    } catch (const PartnerTimeout& error) {
      send_abort(std::string("gave up: ") + error.what());
      throw;
    }
    try {
      decode_message(bytes, size, decoded);
    } catch (const ProtocolError& error) {
      reject(error);
    }
    if (decoded.kind == MessageKind::control && decoded.control.kind == ControlKind::abort) {
      abort_sent = true;  // no reply to an abort
      throw PartnerAborted(decoded.control.reason);
    }
    return decoded;
  }

  void expect_kind(MessageKind wanted, const std::string& context) {
    if (decoded.kind != wanted)
      reject(ProtocolError("message kind", to_string(wanted), to_string(decoded.kind), context));
  }

  void expect_control(ControlKind wanted, const char* name) {
    expect_kind(MessageKind::control, std::string("waiting for the ") + name + " reply");
    if (decoded.control.kind != wanted)
      reject(ProtocolError("control.kind", name,
                           std::to_string(static_cast<int>(decoded.control.kind))));
    expect_index("control.window_index", decoded.control.window_index);
  }

  void expect_index(const char* field, std::uint64_t received) {
    if (received != next_window)
      reject(ProtocolError(field, std::to_string(next_window), std::to_string(received),
                           "windows must come in order, none skipped or repeated"));
  }

  // Our own outgoing data: a non-finite value is a numerical failure here, a wrong size a bug.
  template <typename Check>
  void check_outgoing(const char* what, Check&& check) {
    try {
      check();
    } catch (const ProtocolError& error) {
      send_abort(std::string("the sender's own ") + what + " is invalid: " + error.what());
      if (error.expected().find("finite") != std::string::npos)
        throw NumericalError(std::string("refusing to send ") + what + ": " + error.what());
      throw InternalError(std::string("refusing to send ") + what + ": " + error.what());
    }
  }

  void send(std::span<const std::byte> bytes) { channel.send(bytes); }

  SolverIdentity handshake() {
    require_phase(Phase::fresh, "handshake()");
    send(encoder.hello(self));
    receive(channel.options().connect_deadline, "Hello from the partner");
    expect_kind(MessageKind::hello, "the first message must be Hello");
    partner = decoded.hello;
    try {
      check_partner(self, partner);
    } catch (const ProtocolError& error) {
      reject(error);
    }
    phase = Phase::greeted;
    return partner;
  }

  void finish_locally() {
    phase = Phase::finished;
    channel.flush_on_close(milliseconds(1000));
  }

  void close_unfinished(const char* side) noexcept {
    if (phase != Phase::fresh && phase != Phase::finished)
      send_abort(std::string("the ") + side + " session closed before the run finished");
  }
};

}  // namespace

const char* to_string(SolverRole role) noexcept {
  return role == SolverRole::tool ? "tool" : role == SolverRole::workpiece ? "workpiece" : "?";
}

// ---------------------------------------------------------------------------------- tool side

struct ToolSession::State : SessionCore {
  using SessionCore::SessionCore;
  InterfaceDefinition definition;
};

ToolSession::ToolSession(ChannelOptions options, SolverIdentity self) {
  self.role = SolverRole::tool;
  state_ = std::make_unique<State>(std::move(options), std::move(self));
}

ToolSession::~ToolSession() {
  if (state_) state_->close_unfinished("tool");
}

SolverIdentity ToolSession::handshake() { return state_->handshake(); }

void ToolSession::send_interface(const InterfaceDefinition& definition) {
  auto& s = *state_;
  s.require_phase(Phase::greeted, "send_interface()");
  s.check_outgoing("interface definition", [&] { check_interface_definition(definition); });
  s.definition = definition;
  s.size = {definition.segment_count(), definition.node_count()};
  s.send(s.encoder.interface_definition(definition));
  s.phase = Phase::ready;
}

ToolEvent ToolSession::receive_window() {
  auto& s = *state_;
  s.require_phase(Phase::ready, "receive_window()");
  const milliseconds deadline = s.next_window == 0 ? std::max(s.channel.options().connect_deadline,
                                                              s.channel.options().receive_deadline)
                                                   : s.channel.options().receive_deadline;
  const auto& message =
      s.receive(deadline, "window " + std::to_string(s.next_window) + " from the workpiece");
  ToolEvent event;
  event.window_index = s.next_window;
  if (message.kind == MessageKind::workpiece_to_tool) {
    s.expect_index("window.window_index", message.workpiece_to_tool.window_index);
    event.kind = ToolEvent::Kind::window;
    event.window = std::move(s.decoded.workpiece_to_tool);
    s.phase = Phase::window_open;
    return event;
  }
  if (message.kind != MessageKind::control)
    s.reject(ProtocolError("message kind", "WorkpieceToTool or Control", to_string(message.kind),
                           "waiting for window " + std::to_string(s.next_window)));
  s.expect_index("control.window_index", message.control.window_index);
  if (message.control.kind == ControlKind::checkpoint) {
    event.kind = ToolEvent::Kind::checkpoint;
    s.phase = Phase::checkpoint_open;
    return event;
  }
  // finish: acknowledge, and let the acknowledgement leave before the socket closes.
  s.send(s.encoder.control({ControlKind::finish, s.next_window, {}}));
  s.finish_locally();
  event.kind = ToolEvent::Kind::finish;
  return event;
}

void ToolSession::send_window_result(const ToolToWorkpiece& result) {
  auto& s = *state_;
  s.require_phase(Phase::window_open, "send_window_result()");
  if (result.window_index != s.next_window)
    throw InternalError("send_window_result: window_index " + std::to_string(result.window_index) +
                        " answers window " + std::to_string(s.next_window));
  std::span<const std::byte> bytes;
  s.check_outgoing("window result", [&] { bytes = s.encoder.checked_tool_to_workpiece(result, s.size); });
  s.send(bytes);
  ++s.next_window;
  s.phase = Phase::ready;
}

void ToolSession::confirm_checkpoint() {
  auto& s = *state_;
  s.require_phase(Phase::checkpoint_open, "confirm_checkpoint()");
  s.send(s.encoder.control({ControlKind::checkpoint, s.next_window, {}}));
  s.phase = Phase::ready;
}

void ToolSession::abort(const std::string& reason) noexcept { state_->send_abort(reason); }

const InterfaceDefinition& ToolSession::interface_definition() const { return state_->definition; }

Channel& ToolSession::channel() { return state_->channel; }
void ToolSession::partner_aborted_on_raw_channel() noexcept { state_->abort_sent = true; }

// ----------------------------------------------------------------------------- workpiece side

struct WorkpieceSession::State : SessionCore {
  using SessionCore::SessionCore;
};

WorkpieceSession::WorkpieceSession(ChannelOptions options, SolverIdentity self) {
  self.role = SolverRole::workpiece;
  state_ = std::make_unique<State>(std::move(options), std::move(self));
}

WorkpieceSession::~WorkpieceSession() {
  if (state_) state_->close_unfinished("workpiece");
}

SolverIdentity WorkpieceSession::handshake() { return state_->handshake(); }

InterfaceDefinition WorkpieceSession::receive_interface() {
  auto& s = *state_;
  s.require_phase(Phase::greeted, "receive_interface()");
  s.receive(s.channel.options().connect_deadline, "the interface definition from the tool");
  s.expect_kind(MessageKind::interface_definition, "the tool sends its interface after Hello");
  InterfaceDefinition definition = std::move(s.decoded.interface_definition);
  s.size = {definition.segment_count(), definition.node_count()};
  s.phase = Phase::ready;
  return definition;
}

void WorkpieceSession::send_window(const WorkpieceToTool& loads) {
  auto& s = *state_;
  s.require_phase(Phase::ready, "send_window()");
  if (loads.window_index != s.next_window)
    throw InternalError("send_window: window_index " + std::to_string(loads.window_index) +
                        " but the next window is " + std::to_string(s.next_window));
  std::span<const std::byte> bytes;
  s.check_outgoing("window loads", [&] { bytes = s.encoder.checked_workpiece_to_tool(loads, s.size); });
  s.send(bytes);
  s.phase = Phase::window_open;
}

ToolToWorkpiece WorkpieceSession::receive_window_result() {
  auto& s = *state_;
  s.require_phase(Phase::window_open, "receive_window_result()");
  s.receive(s.channel.options().receive_deadline,
            "the tool's result for window " + std::to_string(s.next_window));
  s.expect_kind(MessageKind::tool_to_workpiece,
                "waiting for the result of window " + std::to_string(s.next_window));
  s.expect_index("result.window_index", s.decoded.tool_to_workpiece.window_index);
  ++s.next_window;
  s.phase = Phase::ready;
  return std::move(s.decoded.tool_to_workpiece);
}

void WorkpieceSession::request_checkpoint() {
  auto& s = *state_;
  s.require_phase(Phase::ready, "request_checkpoint()");
  s.send(s.encoder.control({ControlKind::checkpoint, s.next_window, {}}));
  s.receive(s.channel.options().receive_deadline, "the tool's checkpoint confirmation");
  s.expect_control(ControlKind::checkpoint, "Checkpoint");
}

void WorkpieceSession::finish() {
  auto& s = *state_;
  s.require_phase(Phase::ready, "finish()");
  s.send(s.encoder.control({ControlKind::finish, s.next_window, {}}));
  s.receive(s.channel.options().receive_deadline, "the tool's finish acknowledgement");
  s.expect_control(ControlKind::finish, "Finish");
  s.finish_locally();
}

void WorkpieceSession::abort(const std::string& reason) noexcept { state_->send_abort(reason); }

Channel& WorkpieceSession::channel() { return state_->channel; }
void WorkpieceSession::partner_aborted_on_raw_channel() noexcept { state_->abort_sent = true; }

}  // namespace cosim::coupling
