// Encoding and checked decoding of single coupling messages (no transport): FlatBuffers Verifier,
// file identifier, required fields, array lengths against the interface, finite values. The
// sessions, the mocks, the benchmark and the fuzz harness all go through this one decoder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "cosim/coupling/interface_data.hpp"
#include "cosim/coupling/session.hpp"

namespace cosim::coupling {

enum class MessageKind {
  hello,
  interface_definition,
  workpiece_to_tool,
  tool_to_workpiece,
  control
};
const char* to_string(MessageKind kind) noexcept;

// One decoded message; only the member named by `kind` is filled.
struct DecodedMessage {
  MessageKind kind = MessageKind::hello;
  SolverIdentity hello;
  InterfaceDefinition interface_definition;
  WorkpieceToTool workpiece_to_tool;
  ToolToWorkpiece tool_to_workpiece;
  Control control;
};

// The interface size a window message must match; 0 = not known yet (any consistent size).
struct InterfaceSize {
  std::size_t segments = 0;
  std::size_t nodes = 0;
};

// Verifies and decodes. `bytes` must be 8-byte aligned (Channel::receive guarantees it; use
// decode_unaligned otherwise). Throws ProtocolError naming the field and what was wrong.
void decode_message(std::span<const std::byte> bytes, const InterfaceSize& size,
                    DecodedMessage& out);
// Copies into aligned memory first, then decodes.
void decode_unaligned(std::span<const std::byte> bytes, const InterfaceSize& size,
                      DecodedMessage& out);

// Structural checks of an interface definition (equal array lengths, indices in range, unique
// node ids, non-degenerate segments, finite values). Throws ProtocolError.
void check_interface_definition(const InterfaceDefinition& definition);
// Length and finiteness checks of the window messages against an interface size.
void check_workpiece_to_tool(const WorkpieceToTool& loads, const InterfaceSize& size);
void check_tool_to_workpiece(const ToolToWorkpiece& result, const InterfaceSize& size);

// Builds messages into one reusable buffer; each returned view is valid until the next call.
class Encoder {
 public:
  Encoder();
  ~Encoder();
  Encoder(const Encoder&) = delete;
  Encoder& operator=(const Encoder&) = delete;
  std::span<const std::byte> hello(const SolverIdentity& identity);
  std::span<const std::byte> interface_definition(const InterfaceDefinition& definition);
  std::span<const std::byte> workpiece_to_tool(const WorkpieceToTool& loads);
  std::span<const std::byte> tool_to_workpiece(const ToolToWorkpiece& result);
  // As above, with check_workpiece_to_tool / check_tool_to_workpiece fused into the copy into
  // the buffer (one pass over the arrays instead of two): throws ProtocolError naming the first
  // bad field. The sessions send with these; the unchecked ones serve tests and mocks.
  std::span<const std::byte> checked_workpiece_to_tool(const WorkpieceToTool& loads,
                                                       const InterfaceSize& size);
  std::span<const std::byte> checked_tool_to_workpiece(const ToolToWorkpiece& result,
                                                       const InterfaceSize& size);
  std::span<const std::byte> control(const Control& control);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace cosim::coupling
