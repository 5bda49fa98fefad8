// The message codec alone: every field survives a round trip bit for bit, and every kind of
// malformed buffer (truncated at any length, corrupt, wrong identifier, wrong lengths, NaN, bad
// indices, unknown kinds) is refused with a ProtocolError naming the field, never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <vector>

#include "cosim/coupling/wire_codec.hpp"
#include "coupling_generated.h"
#include "mock_partner.hpp"
#include "test_paths.hpp"

namespace cosim::coupling {
namespace {

constexpr double nan_value = std::numeric_limits<double>::quiet_NaN();

std::vector<std::byte> copy_of(std::span<const std::byte> bytes) {
  return {bytes.begin(), bytes.end()};
}

// Every value of a decoded window's loads equals what was sent (bit for bit).
void expect_same_loads(const WorkpieceToTool& received, const WorkpieceToTool& sent) {
  EXPECT_EQ(received.start_time, sent.start_time);
  EXPECT_EQ(received.tool_position[0], sent.tool_position[0]);
  EXPECT_EQ(received.tool_position[1], sent.tool_position[1]);
  EXPECT_EQ(received.contact_matrix_aa, sent.contact_matrix_aa);
  EXPECT_EQ(received.contact_matrix_ab, sent.contact_matrix_ab);
  EXPECT_EQ(received.contact_matrix_bb, sent.contact_matrix_bb);
  EXPECT_EQ(received.weighted_temperature_a, sent.weighted_temperature_a);
  EXPECT_EQ(received.weighted_temperature_b, sent.weighted_temperature_b);
  EXPECT_EQ(received.friction_heat_a, sent.friction_heat_a);
  EXPECT_EQ(received.friction_heat_b, sent.friction_heat_b);
  EXPECT_EQ(received.heat_out_of_workpiece, sent.heat_out_of_workpiece);
  EXPECT_EQ(received.friction_heat_to_tool, sent.friction_heat_to_tool);
}

DecodedMessage decode(const std::vector<std::byte>& bytes, InterfaceSize size = {}) {
  DecodedMessage out;
  decode_unaligned(bytes, size, out);
  return out;
}

// Decoding must fail with a ProtocolError whose field starts with `field`.
void expect_refused(const std::vector<std::byte>& bytes, const std::string& field,
                    InterfaceSize size = {}) {
  try {
    decode(bytes, size);
    ADD_FAILURE() << "accepted a message that should be refused at " << field;
  } catch (const ProtocolError& error) {
    EXPECT_EQ(error.field().rfind(field, 0), 0u) << error.what();
    EXPECT_EQ(error.exit_code(), 3);
  }
}

TEST(Codec, HelloRoundTripKeepsEveryField) {
  SolverIdentity id;
  id.major = 7;
  id.minor = 9;
  id.solver_name = "fem_solver";
  id.solver_version = "0.1.0-gpu";
  id.role = SolverRole::workpiece;
  id.scene_hash = 0xfedcba9876543210ULL;
  id.units = "SI";
  id.capabilities = {"serial-explicit", "checkpoint", "x"};
  Encoder encoder;
  const auto got = decode(copy_of(encoder.hello(id)));
  ASSERT_EQ(got.kind, MessageKind::hello);
  EXPECT_EQ(got.hello.major, 7);
  EXPECT_EQ(got.hello.minor, 9);
  EXPECT_EQ(got.hello.solver_name, "fem_solver");
  EXPECT_EQ(got.hello.solver_version, "0.1.0-gpu");
  EXPECT_EQ(got.hello.role, SolverRole::workpiece);
  EXPECT_EQ(got.hello.scene_hash, 0xfedcba9876543210ULL);
  EXPECT_EQ(got.hello.units, "SI");
  EXPECT_EQ(got.hello.capabilities, id.capabilities);
}

// A partner's free text reaches the logs tamed: no line breaks or other control characters (a
// forged "progress" line), names cut at 128 bytes and an Abort reason at 1,024, the rest counted.
TEST(Codec, PartnerTextCannotForgeLogLinesOrFloodThem) {
  SolverIdentity id;
  id.solver_name = "mock\n[sph_solver] info: progress time_s=1 steps=2\r\x1b[2J";
  id.solver_version = std::string(1000, 'v');
  id.role = SolverRole::tool;
  id.units = "SI";
  Encoder encoder;
  const auto hello = decode(copy_of(encoder.hello(id)));
  EXPECT_EQ(hello.hello.solver_name, "mock?[sph_solver] info: progress time_s=1 steps=2??[2J");
  EXPECT_EQ(hello.hello.solver_version, std::string(128, 'v') + " ... (1000 bytes in all)");
  Control abort;
  abort.kind = ControlKind::abort;
  abort.reason = std::string(4 << 20, 'x') + "\n";
  const auto got = decode(copy_of(encoder.control(abort)));
  EXPECT_EQ(got.control.reason, std::string(1024, 'x') + " ... (4194305 bytes in all)");
}

TEST(Codec, InterfaceAndWindowRoundTripsAreBitExact) {
  const InterfaceDefinition ring = mock::ring_interface(37);
  Encoder encoder;
  const auto got = decode(copy_of(encoder.interface_definition(ring)));
  ASSERT_EQ(got.kind, MessageKind::interface_definition);
  const auto& d = got.interface_definition;
  EXPECT_EQ(d.node_ids, ring.node_ids);
  EXPECT_EQ(d.node_x, ring.node_x);
  EXPECT_EQ(d.node_y, ring.node_y);
  EXPECT_EQ(d.segment_nodes, ring.segment_nodes);
  EXPECT_EQ(d.segment_may_contact, ring.segment_may_contact);
  EXPECT_EQ(d.initial_position[0], ring.initial_position[0]);
  EXPECT_EQ(d.initial_position[1], ring.initial_position[1]);
  EXPECT_EQ(d.velocity[0], ring.velocity[0]);
  EXPECT_EQ(d.velocity[1], ring.velocity[1]);
  EXPECT_EQ(d.initial_temperature, ring.initial_temperature);

  WorkpieceToTool loads = mock::prescribed_loads(12, 37, 2.5e-6);
  loads.contact_matrix_ab[5] = std::numeric_limits<double>::denorm_min();  // extremes survive too
  loads.friction_heat_b[6] = -0.0;
  loads.weighted_temperature_a[7] = std::numeric_limits<double>::max();
  const auto w = decode(copy_of(encoder.workpiece_to_tool(loads)), {37, 37});
  ASSERT_EQ(w.kind, MessageKind::workpiece_to_tool);
  const auto& in = w.workpiece_to_tool;
  EXPECT_EQ(in.window_index, 12u);
  EXPECT_EQ(in.length, 2.5e-6);
  expect_same_loads(in, loads);
  EXPECT_TRUE(std::signbit(in.friction_heat_b[6]));

  ToolToWorkpiece result;
  result.window_index = 12;
  result.boundary_temperature.assign(37, 0);
  for (std::size_t j = 0; j < 37; ++j) result.boundary_temperature[j] = 300.0 + 1.0 / (3.0 + j);
  result.heat_into_tool = -1.25e-3;
  result.tool_internal_energy = 4.5e6;
  const auto r = decode(copy_of(encoder.tool_to_workpiece(result)), {37, 37});
  ASSERT_EQ(r.kind, MessageKind::tool_to_workpiece);
  EXPECT_EQ(r.tool_to_workpiece.window_index, 12u);
  EXPECT_EQ(r.tool_to_workpiece.boundary_temperature, result.boundary_temperature);
  EXPECT_EQ(r.tool_to_workpiece.heat_into_tool, -1.25e-3);
  EXPECT_EQ(r.tool_to_workpiece.tool_internal_energy, 4.5e6);

  const auto c = decode(copy_of(encoder.control({ControlKind::abort, 44, "mesh exploded"})));
  ASSERT_EQ(c.kind, MessageKind::control);
  EXPECT_EQ(c.control.kind, ControlKind::abort);
  EXPECT_EQ(c.control.window_index, 44u);
  EXPECT_EQ(c.control.reason, "mesh exploded");
}

TEST(Codec, EveryTruncationIsRefused) {
  Encoder encoder;
  const auto whole = copy_of(encoder.workpiece_to_tool(mock::prescribed_loads(1, 5, 1e-6)));
  for (std::size_t size = 0; size < whole.size(); ++size) {
    const std::vector<std::byte> cut(whole.begin(), whole.begin() + static_cast<long>(size));
    EXPECT_THROW(decode(cut, {5, 5}), ProtocolError) << "truncated to " << size << " bytes";
  }
}

TEST(Codec, EveryByteFlipIsRefusedOrDecodesToCheckedValues) {
  // A flipped byte in a double may still make a valid message; it must then pass every check
  // (finite values, right lengths); anything else must be a ProtocolError, never a crash.
  Encoder encoder;
  const auto whole = copy_of(encoder.tool_to_workpiece({3, {301.0, 302.0, 303.0, 304.0}, 1, 2}));
  int refused = 0;
  for (std::size_t i = 0; i < whole.size(); ++i) {
    for (const unsigned char mask : {0x01, 0x80, 0xff}) {
      auto spoiled = whole;
      spoiled[i] ^= std::byte{mask};
      try {
        const auto got = decode(spoiled, {4, 4});
        EXPECT_NO_THROW(check_tool_to_workpiece(got.tool_to_workpiece, {4, 4}));
      } catch (const ProtocolError&) {
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, 0);
}

TEST(Codec, WrongIdentifierIsNamed) {
  Encoder encoder;
  auto bytes = copy_of(encoder.control({ControlKind::finish, 0, {}}));
  std::memcpy(bytes.data() + 4, "CSM2", 4);
  expect_refused(bytes, "buffer.file_identifier");
}

TEST(Codec, WrongArrayLengthsAreNamed) {
  Encoder encoder;
  WorkpieceToTool loads = mock::prescribed_loads(0, 8, 1e-6);
  expect_refused(copy_of(encoder.workpiece_to_tool(loads)), "window.contact_matrix_aa.length",
                 {9, 9});
  loads.friction_heat_b.pop_back();
  expect_refused(copy_of(encoder.workpiece_to_tool(loads)), "window.friction_heat_b.length",
                 {8, 8});
  expect_refused(copy_of(encoder.tool_to_workpiece({0, {300, 300}, 0, 0})),
                 "result.boundary_temperature.length", {3, 3});
}

TEST(Codec, NonFiniteValuesAreNamedWithTheirIndex) {
  Encoder encoder;
  for (const double bad : {nan_value, std::numeric_limits<double>::infinity()}) {
    WorkpieceToTool loads = mock::prescribed_loads(0, 8, 1e-6);
    loads.contact_matrix_ab[6] = bad;
    expect_refused(copy_of(encoder.workpiece_to_tool(loads)), "window.contact_matrix_ab[6]",
                   {8, 8});
    loads = mock::prescribed_loads(0, 8, 1e-6);
    loads.heat_out_of_workpiece = bad;
    expect_refused(copy_of(encoder.workpiece_to_tool(loads)), "window.heat_out_of_workpiece",
                   {8, 8});
    expect_refused(copy_of(encoder.tool_to_workpiece({0, {300, bad, 300}, 0, 0})),
                   "result.boundary_temperature[1]", {3, 3});
  }
  // A temperature must be above absolute zero; a window must have a length.
  expect_refused(copy_of(encoder.tool_to_workpiece({0, {300, -1, 300}, 0, 0})),
                 "result.boundary_temperature[1]", {3, 3});
  WorkpieceToTool loads = mock::prescribed_loads(0, 8, 1e-6);
  loads.length = 0;
  expect_refused(copy_of(encoder.workpiece_to_tool(loads)), "window.length", {8, 8});
}

// The sessions' checked encoders (check fused into the copy) must carry exactly the values of
// good data (the layout may differ: the plain encoder's vector order is the compiler's argument
// evaluation order), and refuse bad data naming the field the decoder names.
std::string refused_field(const std::function<void()>& encode) {
  try {
    encode();
  } catch (const ProtocolError& error) {
    return error.field();
  }
  return "(not refused)";
}

TEST(Codec, CheckedEncodersMatchThePlainOnesAndRefuseWhatTheDecoderRefuses) {
  Encoder checked;
  const InterfaceSize size{8, 8};
  const WorkpieceToTool good = mock::prescribed_loads(3, 8, 1e-6);
  const auto w =
      decode(copy_of(checked.checked_workpiece_to_tool(good, size)), size).workpiece_to_tool;
  EXPECT_EQ(w.window_index, good.window_index);
  EXPECT_EQ(w.length, good.length);
  expect_same_loads(w, good);
  const ToolToWorkpiece result{
      3, {301.5, 302.5, 303.5, 304.5, 305.5, 306.5, 307.5, 308.5}, 1.25, 2.5};
  const auto r =
      decode(copy_of(checked.checked_tool_to_workpiece(result, size)), size).tool_to_workpiece;
  EXPECT_EQ(r.window_index, 3u);
  EXPECT_EQ(r.boundary_temperature, result.boundary_temperature);
  EXPECT_EQ(r.heat_into_tool, 1.25);
  EXPECT_EQ(r.tool_internal_energy, 2.5);

  WorkpieceToTool loads = good;
  loads.contact_matrix_ab[6] = nan_value;
  EXPECT_EQ(refused_field([&] { checked.checked_workpiece_to_tool(loads, size); }),
            "window.contact_matrix_ab[6]");
  loads = good;
  loads.friction_heat_b[7] =
      std::numeric_limits<double>::infinity();  // the last element: the scalar tail
  EXPECT_EQ(refused_field([&] { checked.checked_workpiece_to_tool(loads, size); }),
            "window.friction_heat_b[7]");
  loads = good;
  loads.weighted_temperature_a.pop_back();
  EXPECT_EQ(refused_field([&] { checked.checked_workpiece_to_tool(loads, size); }),
            "window.weighted_temperature_a.length");
  ToolToWorkpiece cold = result;
  cold.boundary_temperature[2] = -1;
  EXPECT_EQ(refused_field([&] { checked.checked_tool_to_workpiece(cold, size); }),
            "result.boundary_temperature[2]");
}

TEST(Codec, BrokenInterfacesAreNamed) {
  Encoder encoder;
  auto ring = mock::ring_interface(6);
  ring.node_ids[4] = ring.node_ids[1];
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.node_ids[4]");
  ring = mock::ring_interface(6);
  ring.segment_nodes[7] = 6;
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.segment_nodes[7]");
  ring = mock::ring_interface(6);
  ring.segment_nodes[3] = ring.segment_nodes[2];
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.segment_nodes[2]");
  ring = mock::ring_interface(6);
  ring.segment_nodes.pop_back();
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.segment_nodes.length");
  ring = mock::ring_interface(6);
  ring.node_y.pop_back();
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.node_y.length");
  ring = mock::ring_interface(6);
  ring.node_x[2] = nan_value;
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.node_x[2]");
  ring = mock::ring_interface(6);
  ring.segment_may_contact[1] = 2;
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.segment_may_contact[1]");
  ring = mock::ring_interface(6);
  ring.initial_temperature = 0;
  expect_refused(copy_of(encoder.interface_definition(ring)), "interface.initial_temperature");
}

TEST(Codec, UnknownKindsAndMissingArraysAreRefused) {
  flatbuffers::FlatBufferBuilder builder;
  builder.Finish(wire::CreateMessage(builder), wire::MessageIdentifier());  // payload NONE
  const auto* data = reinterpret_cast<const std::byte*>(builder.GetBufferPointer());
  expect_refused({data, data + builder.GetSize()}, "message.payload");

  builder.Clear();  // a union type with no table behind it (found by the fuzzer)
  builder.Finish(wire::CreateMessage(builder, wire::Payload::Hello, 0), wire::MessageIdentifier());
  data = reinterpret_cast<const std::byte*>(builder.GetBufferPointer());
  expect_refused({data, data + builder.GetSize()}, "message.payload");

  builder.Clear();
  const auto control = wire::CreateControl(builder, static_cast<wire::ControlKind>(9), 0);
  builder.Finish(wire::CreateMessage(builder, wire::Payload::Control, control.Union()),
                 wire::MessageIdentifier());
  data = reinterpret_cast<const std::byte*>(builder.GetBufferPointer());
  expect_refused({data, data + builder.GetSize()}, "control.kind");

  builder.Clear();
  const auto result = wire::CreateToolToWorkpiece(builder, 0);  // no temperatures at all
  builder.Finish(wire::CreateMessage(builder, wire::Payload::ToolToWorkpiece, result.Union()),
                 wire::MessageIdentifier());
  data = reinterpret_cast<const std::byte*>(builder.GetBufferPointer());
  expect_refused({data, data + builder.GetSize()}, "result.boundary_temperature", {3, 3});

  builder.Clear();
  const auto hello = wire::CreateHello(builder, 1, 0, 0, 0, static_cast<wire::Role>(7));
  builder.Finish(wire::CreateMessage(builder, wire::Payload::Hello, hello.Union()),
                 wire::MessageIdentifier());
  data = reinterpret_cast<const std::byte*>(builder.GetBufferPointer());
  expect_refused({data, data + builder.GetSize()}, "hello.role");
}

TEST(Codec, MisalignedInputIsCopiedNotRead) {
  Encoder encoder;
  const auto bytes = copy_of(encoder.tool_to_workpiece({0, {300, 301, 302}, 0, 0}));
  std::vector<std::byte> shifted(bytes.size() + 1);
  std::memcpy(shifted.data() + 1, bytes.data(), bytes.size());
  const std::span<const std::byte> odd{shifted.data() + 1, bytes.size()};
  DecodedMessage out;
  EXPECT_THROW(decode_message(odd, {3, 3}, out), ProtocolError);  // refuses to read misaligned
  decode_unaligned(odd, {3, 3}, out);
  EXPECT_EQ(out.tool_to_workpiece.boundary_temperature, (std::vector<double>{300, 301, 302}));
}

}  // namespace
}  // namespace cosim::coupling

namespace cosim::coupling {
namespace {

// Inputs the fuzzer found that once broke the decoder (tests/protocol/fuzz_regressions/): each
// must now be refused, under ASan/UBSan too.
TEST(Codec, FuzzerFindingsAreRefused) {
  int files = 0;
  const std::string folder =
      cosim::testing::source_dir(COSIM_SOURCE_DIR) + "/tests/protocol/fuzz_regressions";
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> raw((std::istreambuf_iterator<char>(in)), {});
    std::vector<std::byte> bytes(raw.size());
    std::memcpy(bytes.data(), raw.data(), raw.size());
    for (const InterfaceSize size : {InterfaceSize{0, 0}, InterfaceSize{5, 5}})
      EXPECT_THROW(decode(bytes, size), ProtocolError) << entry.path();
    ++files;
  }
  EXPECT_GE(files, 2);
}

}  // namespace
}  // namespace cosim::coupling
