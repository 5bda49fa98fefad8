// FlatBuffers encoding and the checked decoder of coupling messages (schemas/coupling.fbs):
// Verifier and identifier first, then required fields, lengths and finite values, copying out.
#include "cosim/coupling/wire_codec.hpp"

#include <flatbuffers/flatbuffers.h>

#include <array>
#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <unordered_set>
#include <vector>

#include "cosim/coupling/interface_terms.hpp"
#include "cosim/coupling/protocol_errors.hpp"
#include "coupling_generated.h"

namespace cosim::coupling {
namespace wire = cosim::wire;

namespace {

std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

std::string indexed(const char* field, std::size_t i) {
  return std::string(field) + "[" + std::to_string(i) + "]";
}

void require_finite(const char* field, double value) {
  if (!std::isfinite(value)) throw ProtocolError(field, "a finite number", number_text(value));
}

// Copies a vector of scalars out of the buffer; null or a wrong length is an error.
template <typename T>
void copy_vector(const flatbuffers::Vector<T>* source, const char* field, std::size_t expected,
                 std::vector<T>& out) {
  if (source == nullptr) throw ProtocolError(field, "an array", "no such field");
  if (expected != 0 && source->size() != expected)
    throw ProtocolError(std::string(field) + ".length", std::to_string(expected),
                        std::to_string(source->size()));
  out.resize(source->size());
  if (!out.empty()) std::memcpy(out.data(), source->data(), out.size() * sizeof(T));
}

// True when every value is finite (and, with `positive`, > 0), in one branch-free pass; with a
// `target`, the values are also stored there in the same pass. x - x is 0 for a finite x and NaN
// for inf or NaN. (SSE2: GCC does not vectorise the scalar form on baseline x86-64, which runs
// 2 to 3 times slower.)
bool scan_values(const double* source, std::size_t n, double* target, bool positive) {
  std::size_t i = 0;
  bool good = true;
#if defined(__SSE2__)
  const __m128d zero = _mm_setzero_pd();
  const __m128d floor = positive ? zero : _mm_set1_pd(-std::numeric_limits<double>::infinity());
  __m128d bad_even = zero, bad_odd = zero;
  for (; i + 4 <= n; i += 4) {
    const __m128d a = _mm_loadu_pd(source + i), b = _mm_loadu_pd(source + i + 2);
    if (target != nullptr) {
      _mm_storeu_pd(target + i, a);
      _mm_storeu_pd(target + i + 2, b);
    }
    const __m128d da = _mm_sub_pd(a, a), db = _mm_sub_pd(b, b);
    bad_even = _mm_or_pd(bad_even, _mm_or_pd(_mm_cmpunord_pd(da, da), _mm_cmpngt_pd(a, floor)));
    bad_odd = _mm_or_pd(bad_odd, _mm_or_pd(_mm_cmpunord_pd(db, db), _mm_cmpngt_pd(b, floor)));
  }
  good = _mm_movemask_pd(_mm_or_pd(bad_even, bad_odd)) == 0;
#endif
  for (; i < n; ++i) {
    double value;
    std::memcpy(&value, source + i, sizeof value);  // `source` may be misaligned
    if (target != nullptr) target[i] = value;
    good &= std::isfinite(value) && (!positive || value > 0);
  }
  return good;
}

// Names the first value that breaks the rule (called only once a check has failed).
[[noreturn]] void refuse_value(const char* field, const std::vector<double>& values,
                               bool positive) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]) || (positive && !(values[i] > 0)))
      throw ProtocolError(indexed(field, i), positive ? "a finite number > 0" : "a finite number",
                          number_text(values[i]));
  throw ProtocolError(field, "finite values", "a non-finite value");
}

void check_finite(const char* field, const std::vector<double>& values, bool positive = false) {
  if (!scan_values(values.data(), values.size(), nullptr, positive))
    refuse_value(field, values, positive);
}

// As copy_vector, and every value must be finite (and, with `positive`, > 0): one pass.
void copy_finite(const flatbuffers::Vector<double>* source, const char* field, std::size_t expected,
                 std::vector<double>& out, bool positive = false) {
  if (source == nullptr) throw ProtocolError(field, "an array", "no such field");
  if (expected != 0 && source->size() != expected)
    throw ProtocolError(std::string(field) + ".length", std::to_string(expected),
                        std::to_string(source->size()));
  // A FlatBuffers builder aligns a vector to its element size; the Verifier checks only 4 bytes
  // (found by the fuzzer). A misaligned vector of doubles is malformed.
  if (source->size() != 0 &&
      reinterpret_cast<std::uintptr_t>(source->data()) % alignof(double) != 0)
    throw ProtocolError(field, "a vector of 8-byte aligned doubles", "a misaligned vector");
  out.resize(source->size());
  const auto* values = reinterpret_cast<const double*>(source->data());
  if (!scan_values(values, out.size(), out.data(), positive)) refuse_value(field, out, positive);
}

void require_length(const char* field, std::size_t expected, std::size_t received) {
  if (expected != received)
    throw ProtocolError(std::string(field) + ".length", std::to_string(expected),
                        std::to_string(received));
}

std::string string_or_empty(const flatbuffers::String* text) {
  return text == nullptr ? std::string() : text->str();
}

// A partner's free text as it may enter the logs: control characters (a line break could forge
// a log line the launcher parses) as '?', at most `limit` bytes, the rest counted.
std::string partner_text(const flatbuffers::String* text, std::size_t limit) {
  std::string out = string_or_empty(text);
  const std::size_t size = out.size();
  if (size > limit) out.resize(limit);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  if (size > limit) out += " ... (" + std::to_string(size) + " bytes in all)";
  return out;
}
constexpr std::size_t name_limit = 128, reason_limit = 1024;

void decode_hello(const wire::Hello& hello, SolverIdentity& out) {
  out.major = hello.protocol_major();
  out.minor = hello.protocol_minor();
  out.solver_name = partner_text(hello.solver_name(), name_limit);
  out.solver_version = partner_text(hello.solver_version(), name_limit);
  switch (hello.role()) {
    case wire::Role::Workpiece:
      out.role = SolverRole::workpiece;
      break;
    case wire::Role::Tool:
      out.role = SolverRole::tool;
      break;
    default:
      throw ProtocolError("hello.role", "Workpiece (1) or Tool (2)",
                          std::to_string(static_cast<int>(hello.role())));
  }
  out.scene_hash = hello.scene_hash();
  out.units = partner_text(hello.units(), name_limit);
  out.capabilities.clear();
  if (hello.capabilities() != nullptr)
    for (const auto* capability : *hello.capabilities())
      out.capabilities.push_back(partner_text(capability, name_limit));
}

void decode_interface(const wire::InterfaceDefinition& in, InterfaceDefinition& out) {
  copy_vector(in.node_ids(), "interface.node_ids", 0, out.node_ids);
  const std::size_t nodes = out.node_ids.size();
  if (nodes < 2)
    throw ProtocolError("interface.node_ids.length", "at least 2", std::to_string(nodes));
  copy_finite(in.node_x(), "interface.node_x", nodes, out.node_x);
  copy_finite(in.node_y(), "interface.node_y", nodes, out.node_y);
  copy_vector(in.segment_nodes(), "interface.segment_nodes", 0, out.segment_nodes);
  copy_vector(in.segment_may_contact(), "interface.segment_may_contact", 0,
              out.segment_may_contact);
  out.initial_position[0] = in.initial_position_x();
  out.initial_position[1] = in.initial_position_y();
  out.velocity[0] = in.velocity_x();
  out.velocity[1] = in.velocity_y();
  out.initial_temperature = in.initial_temperature();
  check_interface_definition(out);
}

// The window's segment terms on the wire, in SegmentTerm order (interface_terms.hpp), and their
// field names in messages ("window.contact_matrix_aa").
std::array<const flatbuffers::Vector<double>*, segment_term_count> wire_segment_terms(
    const wire::WorkpieceToTool& in) {
  return {in.contact_matrix_aa(),      in.contact_matrix_ab(),      in.contact_matrix_bb(),
          in.weighted_temperature_a(), in.weighted_temperature_b(), in.friction_heat_a(),
          in.friction_heat_b()};
}
const std::array<std::string, segment_term_count> window_field_names = [] {
  std::array<std::string, segment_term_count> names;
  for (std::size_t k = 0; k < segment_term_count; ++k)
    names[k] = std::string("window.") + segment_term_names[k];
  return names;
}();

void decode_loads(const wire::WorkpieceToTool& in, const InterfaceSize& size,
                  WorkpieceToTool& out) {
  out.window_index = in.window_index();
  out.start_time = in.start_time();
  out.length = in.length();
  out.tool_position[0] = in.tool_position_x();
  out.tool_position[1] = in.tool_position_y();
  std::size_t segments = size.segments;
  if (segments == 0 && in.contact_matrix_aa() != nullptr) segments = in.contact_matrix_aa()->size();
  const auto arrays = wire_segment_terms(in);
  for (std::size_t k = 0; k < segment_term_count; ++k)
    copy_finite(arrays[k], window_field_names[k].c_str(), segments, out.*segment_term_fields[k]);
  out.heat_out_of_workpiece = in.heat_out_of_workpiece();
  out.friction_heat_to_tool = in.friction_heat_to_tool();
  require_finite("window.start_time", out.start_time);
  require_finite("window.length", out.length);
  if (!(out.length > 0)) throw ProtocolError("window.length", "> 0 s", number_text(out.length));
  require_finite("window.tool_position_x", out.tool_position[0]);
  require_finite("window.tool_position_y", out.tool_position[1]);
  require_finite("window.heat_out_of_workpiece", out.heat_out_of_workpiece);
  require_finite("window.friction_heat_to_tool", out.friction_heat_to_tool);
}

void decode_result(const wire::ToolToWorkpiece& in, const InterfaceSize& size,
                   ToolToWorkpiece& out) {
  out.window_index = in.window_index();
  copy_finite(in.boundary_temperature(), "result.boundary_temperature", size.nodes,
              out.boundary_temperature, true);
  out.heat_into_tool = in.heat_into_tool();
  out.tool_internal_energy = in.tool_internal_energy();
  require_finite("result.heat_into_tool", out.heat_into_tool);
  require_finite("result.tool_internal_energy", out.tool_internal_energy);
}

void decode_control(const wire::Control& in, Control& out) {
  switch (in.kind()) {
    case wire::ControlKind::Checkpoint:
      out.kind = ControlKind::checkpoint;
      break;
    case wire::ControlKind::Finish:
      out.kind = ControlKind::finish;
      break;
    case wire::ControlKind::Abort:
      out.kind = ControlKind::abort;
      break;
    default:
      throw ProtocolError("control.kind", "Checkpoint (1), Finish (2) or Abort (3)",
                          std::to_string(static_cast<int>(in.kind())));
  }
  out.window_index = in.window_index();
  out.reason = partner_text(in.reason(), reason_limit);
}

}  // namespace

const char* to_string(MessageKind kind) noexcept {
  switch (kind) {
    case MessageKind::hello:
      return "Hello";
    case MessageKind::interface_definition:
      return "InterfaceDefinition";
    case MessageKind::workpiece_to_tool:
      return "WorkpieceToTool";
    case MessageKind::tool_to_workpiece:
      return "ToolToWorkpiece";
    case MessageKind::control:
      return "Control";
  }
  return "?";
}

void check_interface_definition(const InterfaceDefinition& d) {
  const std::size_t nodes = d.node_ids.size();
  if (nodes < 2)
    throw ProtocolError("interface.node_ids.length", "at least 2", std::to_string(nodes));
  require_length("interface.node_x", nodes, d.node_x.size());
  require_length("interface.node_y", nodes, d.node_y.size());
  check_finite("interface.node_x", d.node_x);
  check_finite("interface.node_y", d.node_y);
  if (d.segment_nodes.empty() || d.segment_nodes.size() % 2 != 0)
    throw ProtocolError("interface.segment_nodes.length", "an even number > 0",
                        std::to_string(d.segment_nodes.size()));
  const std::size_t segments = d.segment_nodes.size() / 2;
  require_length("interface.segment_may_contact", segments, d.segment_may_contact.size());
  std::unordered_set<std::uint32_t> ids;
  for (std::size_t k = 0; k < nodes; ++k)
    if (!ids.insert(d.node_ids[k]).second)
      throw ProtocolError(indexed("interface.node_ids", k), "a node id not used before",
                          std::to_string(d.node_ids[k]));
  for (std::size_t s = 0; s < segments; ++s) {
    const std::uint32_t a = d.segment_nodes[2 * s], b = d.segment_nodes[2 * s + 1];
    for (std::uint32_t node : {a, b})
      if (node >= nodes)
        throw ProtocolError(indexed("interface.segment_nodes", 2 * s + (node == b ? 1 : 0)),
                            "a boundary node index < " + std::to_string(nodes),
                            std::to_string(node));
    if (d.node_x[a] == d.node_x[b] && d.node_y[a] == d.node_y[b])
      throw ProtocolError(
          indexed("interface.segment_nodes", 2 * s), "a segment of length > 0",
          "nodes " + std::to_string(a) + " and " + std::to_string(b) + " at the same point");
    if (d.segment_may_contact[s] > 1)
      throw ProtocolError(indexed("interface.segment_may_contact", s), "0 or 1",
                          std::to_string(d.segment_may_contact[s]));
  }
  require_finite("interface.initial_position_x", d.initial_position[0]);
  require_finite("interface.initial_position_y", d.initial_position[1]);
  require_finite("interface.velocity_x", d.velocity[0]);
  require_finite("interface.velocity_y", d.velocity[1]);
  if (!std::isfinite(d.initial_temperature) || !(d.initial_temperature > 0))
    throw ProtocolError("interface.initial_temperature", "a finite temperature > 0 K",
                        number_text(d.initial_temperature));
}

namespace {
// The window loads' arrays with their field names, in wire order.
std::array<std::pair<const char*, const std::vector<double>*>, segment_term_count> load_arrays(
    const WorkpieceToTool& w) {
  std::array<std::pair<const char*, const std::vector<double>*>, segment_term_count> arrays;
  for (std::size_t k = 0; k < segment_term_count; ++k)
    arrays[k] = {window_field_names[k].c_str(), &(w.*segment_term_fields[k])};
  return arrays;
}

// Everything of check_workpiece_to_tool but the arrays' values (lengths, scalars).
void check_workpiece_to_tool_shape(const WorkpieceToTool& w, const InterfaceSize& size) {
  const std::size_t n = size.segments != 0 ? size.segments : w.contact_matrix_aa.size();
  for (const auto& [field, values] : load_arrays(w)) require_length(field, n, values->size());
  require_finite("window.start_time", w.start_time);
  if (!std::isfinite(w.length) || !(w.length > 0))
    throw ProtocolError("window.length", "a finite length > 0 s", number_text(w.length));
  require_finite("window.tool_position_x", w.tool_position[0]);
  require_finite("window.tool_position_y", w.tool_position[1]);
  require_finite("window.heat_out_of_workpiece", w.heat_out_of_workpiece);
  require_finite("window.friction_heat_to_tool", w.friction_heat_to_tool);
}

void check_tool_to_workpiece_shape(const ToolToWorkpiece& r, const InterfaceSize& size) {
  if (size.nodes != 0)
    require_length("result.boundary_temperature", size.nodes, r.boundary_temperature.size());
  require_finite("result.heat_into_tool", r.heat_into_tool);
  require_finite("result.tool_internal_energy", r.tool_internal_energy);
}
}  // namespace

void check_workpiece_to_tool(const WorkpieceToTool& w, const InterfaceSize& size) {
  check_workpiece_to_tool_shape(w, size);
  for (const auto& [field, values] : load_arrays(w)) check_finite(field, *values);
}

void check_tool_to_workpiece(const ToolToWorkpiece& r, const InterfaceSize& size) {
  check_tool_to_workpiece_shape(r, size);
  check_finite("result.boundary_temperature", r.boundary_temperature, true);
}

void decode_message(std::span<const std::byte> bytes, const InterfaceSize& size,
                    DecodedMessage& out) {
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  if (reinterpret_cast<std::uintptr_t>(data) % 8 != 0)
    throw ProtocolError("buffer", "8-byte aligned memory", "a misaligned buffer",
                        "a bug: use decode_unaligned");
  if (bytes.size() < 8)
    throw ProtocolError("buffer", "a FlatBuffers message of at least 8 bytes",
                        std::to_string(bytes.size()) + " bytes");
  if (!wire::MessageBufferHasIdentifier(data)) {
    std::string got;
    for (int i = 4; i < 8; ++i) {
      const auto c = static_cast<unsigned char>(data[i]);
      got += (c >= 32 && c < 127) ? static_cast<char>(c) : '?';
    }
    throw ProtocolError("buffer.file_identifier", "\"CSM1\"", "\"" + got + "\"");
  }
  flatbuffers::Verifier verifier(data, bytes.size(), /*max_depth=*/16, /*max_tables=*/64);
  if (!wire::VerifyMessageBuffer(verifier))
    throw ProtocolError(
        "buffer", "a well-formed coupling Message (FlatBuffers Verifier)",
        "a malformed or truncated buffer of " + std::to_string(bytes.size()) + " bytes");
  const wire::Message* message = wire::GetMessage(data);
  // A union type with no table behind it is a malformed message too.
  auto present = [](const auto* table, const char* name) -> decltype(auto) {
    if (table == nullptr)
      throw ProtocolError("message.payload", std::string("a ") + name + " table", "none");
    return *table;
  };
  switch (message->payload_type()) {
    case wire::Payload::Hello:
      out.kind = MessageKind::hello;
      decode_hello(present(message->payload_as_Hello(), "Hello"), out.hello);
      return;
    case wire::Payload::InterfaceDefinition:
      out.kind = MessageKind::interface_definition;
      decode_interface(present(message->payload_as_InterfaceDefinition(), "InterfaceDefinition"),
                       out.interface_definition);
      return;
    case wire::Payload::WorkpieceToTool:
      out.kind = MessageKind::workpiece_to_tool;
      decode_loads(present(message->payload_as_WorkpieceToTool(), "WorkpieceToTool"), size,
                   out.workpiece_to_tool);
      return;
    case wire::Payload::ToolToWorkpiece:
      out.kind = MessageKind::tool_to_workpiece;
      decode_result(present(message->payload_as_ToolToWorkpiece(), "ToolToWorkpiece"), size,
                    out.tool_to_workpiece);
      return;
    case wire::Payload::Control:
      out.kind = MessageKind::control;
      decode_control(present(message->payload_as_Control(), "Control"), out.control);
      return;
    default:
      break;
  }
  throw ProtocolError("message.payload",
                      "Hello, InterfaceDefinition, WorkpieceToTool, "
                      "ToolToWorkpiece or Control",
                      "payload type " + std::to_string(static_cast<int>(message->payload_type())));
}

void decode_unaligned(std::span<const std::byte> bytes, const InterfaceSize& size,
                      DecodedMessage& out) {
  std::vector<std::uint64_t> aligned((bytes.size() + 7) / 8);
  if (!bytes.empty()) std::memcpy(aligned.data(), bytes.data(), bytes.size());
  decode_message({reinterpret_cast<const std::byte*>(aligned.data()), bytes.size()}, size, out);
}

// ---------------------------------------------------------------------------------- encoding

struct Encoder::State {
  flatbuffers::FlatBufferBuilder builder{1 << 16};

  template <typename Table>
  std::span<const std::byte> finish(wire::Payload type, flatbuffers::Offset<Table> payload) {
    const auto message = wire::CreateMessage(builder, type, payload.Union());
    wire::FinishMessageBuffer(builder, message);
    return {reinterpret_cast<const std::byte*>(builder.GetBufferPointer()), builder.GetSize()};
  }
};

Encoder::Encoder() : state_(std::make_unique<State>()) {}
Encoder::~Encoder() = default;

std::span<const std::byte> Encoder::hello(const SolverIdentity& id) {
  auto& b = state_->builder;
  b.Clear();
  std::vector<flatbuffers::Offset<flatbuffers::String>> capabilities;
  for (const auto& capability : id.capabilities) capabilities.push_back(b.CreateString(capability));
  const auto hello = wire::CreateHello(
      b, id.major, id.minor, b.CreateString(id.solver_name), b.CreateString(id.solver_version),
      id.role == SolverRole::tool ? wire::Role::Tool : wire::Role::Workpiece, id.scene_hash,
      b.CreateString(id.units), b.CreateVector(capabilities));
  return state_->finish(wire::Payload::Hello, hello);
}

std::span<const std::byte> Encoder::interface_definition(const InterfaceDefinition& d) {
  auto& b = state_->builder;
  b.Clear();
  const auto definition = wire::CreateInterfaceDefinition(
      b, b.CreateVector(d.node_ids), b.CreateVector(d.node_x), b.CreateVector(d.node_y),
      b.CreateVector(d.segment_nodes), b.CreateVector(d.segment_may_contact), d.initial_position[0],
      d.initial_position[1], d.velocity[0], d.velocity[1], d.initial_temperature);
  return state_->finish(wire::Payload::InterfaceDefinition, definition);
}

std::span<const std::byte> Encoder::workpiece_to_tool(const WorkpieceToTool& w) {
  auto& b = state_->builder;
  b.Clear();
  std::array<flatbuffers::Offset<flatbuffers::Vector<double>>, segment_term_count> terms;
  for (std::size_t k = 0; k < segment_term_count; ++k)
    terms[k] = b.CreateVector(w.*segment_term_fields[k]);
  const auto loads = wire::CreateWorkpieceToTool(
      b, w.window_index, w.start_time, w.length, w.tool_position[0], w.tool_position[1],
      terms[term_contact_matrix_aa], terms[term_contact_matrix_ab], terms[term_contact_matrix_bb],
      terms[term_weighted_temperature_a], terms[term_weighted_temperature_b],
      terms[term_friction_heat_a], terms[term_friction_heat_b], w.heat_out_of_workpiece,
      w.friction_heat_to_tool);
  return state_->finish(wire::Payload::WorkpieceToTool, loads);
}

std::span<const std::byte> Encoder::tool_to_workpiece(const ToolToWorkpiece& r) {
  auto& b = state_->builder;
  b.Clear();
  const auto result =
      wire::CreateToolToWorkpiece(b, r.window_index, b.CreateVector(r.boundary_temperature),
                                  r.heat_into_tool, r.tool_internal_energy);
  return state_->finish(wire::Payload::ToolToWorkpiece, result);
}

namespace {
// A vector of doubles copied into the builder and checked in the same pass.
flatbuffers::Offset<flatbuffers::Vector<double>> create_checked_vector(
    flatbuffers::FlatBufferBuilder& b, const char* field, const std::vector<double>& values,
    bool positive = false) {
  double* target = nullptr;
  const auto offset = b.CreateUninitializedVector(values.size(), &target);
  if (!scan_values(values.data(), values.size(), target, positive))
    refuse_value(field, values, positive);
  return offset;
}
}  // namespace

std::span<const std::byte> Encoder::checked_workpiece_to_tool(const WorkpieceToTool& w,
                                                              const InterfaceSize& size) {
  check_workpiece_to_tool_shape(w, size);
  auto& b = state_->builder;
  b.Clear();
  const auto arrays = load_arrays(w);
  std::array<flatbuffers::Offset<flatbuffers::Vector<double>>, 7> vectors;
  for (std::size_t k = 0; k < arrays.size(); ++k)
    vectors[k] = create_checked_vector(b, arrays[k].first, *arrays[k].second);
  const auto loads = wire::CreateWorkpieceToTool(
      b, w.window_index, w.start_time, w.length, w.tool_position[0], w.tool_position[1], vectors[0],
      vectors[1], vectors[2], vectors[3], vectors[4], vectors[5], vectors[6],
      w.heat_out_of_workpiece, w.friction_heat_to_tool);
  return state_->finish(wire::Payload::WorkpieceToTool, loads);
}

std::span<const std::byte> Encoder::checked_tool_to_workpiece(const ToolToWorkpiece& r,
                                                              const InterfaceSize& size) {
  check_tool_to_workpiece_shape(r, size);
  auto& b = state_->builder;
  b.Clear();
  const auto temperatures =
      create_checked_vector(b, "result.boundary_temperature", r.boundary_temperature, true);
  const auto result = wire::CreateToolToWorkpiece(b, r.window_index, temperatures, r.heat_into_tool,
                                                  r.tool_internal_energy);
  return state_->finish(wire::Payload::ToolToWorkpiece, result);
}

std::span<const std::byte> Encoder::control(const Control& c) {
  auto& b = state_->builder;
  b.Clear();
  const wire::ControlKind kind = c.kind == ControlKind::checkpoint ? wire::ControlKind::Checkpoint
                                 : c.kind == ControlKind::finish   ? wire::ControlKind::Finish
                                                                   : wire::ControlKind::Abort;
  const auto control = wire::CreateControl(b, kind, c.window_index, b.CreateString(c.reason));
  return state_->finish(wire::Payload::Control, control);
}

}  // namespace cosim::coupling
