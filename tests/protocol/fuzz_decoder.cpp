// libFuzzer harness of the coupling message decoder: any byte string must either be refused
// with a ProtocolError or decode to a message that re-encodes and decodes to the same values.
// Built with clang++ -fsanitize=fuzzer,address,undefined (tests/protocol/CMakeLists.txt).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "cosim/coupling/protocol_errors.hpp"
#include "cosim/coupling/wire_codec.hpp"

namespace {

using namespace cosim::coupling;

void write_seed(const std::filesystem::path& dir, const char* name,
                std::span<const std::byte> bytes) {
  std::ofstream out(dir / name, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// Valid messages of every kind, so the fuzzer starts from the real structure.
void write_seed_corpus(const std::filesystem::path& dir) {
  Encoder encoder;
  SolverIdentity hello;
  hello.solver_name = "seed";
  hello.capabilities = {"serial-explicit"};
  write_seed(dir, "hello", encoder.hello(hello));
  InterfaceDefinition ring;
  for (std::uint32_t j = 0; j < 5; ++j) {
    ring.node_ids.push_back(10 + j);
    ring.node_x.push_back(j == 1 || j == 2 ? 1e-3 : 0.0);
    ring.node_y.push_back(j >= 2 && j <= 3 ? 1e-3 : 0.5e-3 * (j == 4));
    ring.segment_nodes.push_back(j);
    ring.segment_nodes.push_back((j + 1) % 5);
    ring.segment_may_contact.push_back(j % 2);
  }
  write_seed(dir, "interface", encoder.interface_definition(ring));
  WorkpieceToTool loads;
  loads.window_index = 2;
  loads.length = 1e-6;
  for (auto* v : {&loads.contact_matrix_aa, &loads.contact_matrix_ab, &loads.contact_matrix_bb,
                  &loads.weighted_temperature_a, &loads.weighted_temperature_b,
                  &loads.friction_heat_a, &loads.friction_heat_b})
    v->assign(5, 1.5);
  write_seed(dir, "window", encoder.workpiece_to_tool(loads));
  write_seed(dir, "result", encoder.tool_to_workpiece({2, {300, 301, 302, 303, 304}, 1.0, 2.0}));
  write_seed(dir, "abort", encoder.control({ControlKind::abort, 3, "reason"}));
}

bool same(const WorkpieceToTool& a, const WorkpieceToTool& b) {
  return a.window_index == b.window_index && a.contact_matrix_aa == b.contact_matrix_aa &&
         a.contact_matrix_ab == b.contact_matrix_ab && a.contact_matrix_bb == b.contact_matrix_bb &&
         a.weighted_temperature_a == b.weighted_temperature_a &&
         a.weighted_temperature_b == b.weighted_temperature_b &&
         a.friction_heat_a == b.friction_heat_a && a.friction_heat_b == b.friction_heat_b &&
         a.length == b.length && a.start_time == b.start_time;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  // The first argument that is a folder is the corpus: seed it when it is empty.
  for (int i = 1; i < *argc; ++i) {
    const std::filesystem::path dir = (*argv)[i];
    if ((*argv)[i][0] != '-' && std::filesystem::is_directory(dir)) {
      if (std::filesystem::is_empty(dir)) write_seed_corpus(dir);
      break;
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes{reinterpret_cast<const std::byte*>(data), size};
  for (const InterfaceSize interface_size : {InterfaceSize{0, 0}, InterfaceSize{5, 5}}) {
    DecodedMessage message;
    try {
      decode_unaligned(bytes, interface_size, message);
    } catch (const ProtocolError&) {
      continue;  // refused: fine
    }
    if (message.kind == MessageKind::workpiece_to_tool) {
      Encoder encoder;
      const auto again = encoder.workpiece_to_tool(message.workpiece_to_tool);
      DecodedMessage second;
      decode_unaligned(again, interface_size, second);  // must not throw
      if (!same(message.workpiece_to_tool, second.workpiece_to_tool)) std::abort();
    }
  }
  return 0;
}
