// bench_protocol: round-trip time of a realistic coupling window (2,000 boundary nodes: a
// WorkpieceToTool of 7 x 2,000 doubles out, a ToolToWorkpiece of 2,000 temperatures back) between
// two processes over ipc and tcp, through the full protocol and through bare ZeroMQ PAIR sockets
// with the same bytes; and the protocol's own encode / verify / decode cost, in process.
// usage: bench_protocol [--nodes N] [--round-trips N]
#include <sys/wait.h>
#include <unistd.h>
#include <zmq.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cosim/coupling/session.hpp"
#include "cosim/coupling/wire_codec.hpp"
#include "mock_partner.hpp"

namespace {

using namespace cosim::coupling;
using Clock = std::chrono::steady_clock;

struct Stats {
  double median_us, p99_us;
};

Stats stats(std::vector<double> samples_us) {
  std::sort(samples_us.begin(), samples_us.end());
  const auto at = [&](double q) {
    return samples_us[std::min(samples_us.size() - 1,
                               static_cast<std::size_t>(q * samples_us.size()))];
  };
  return {at(0.5), at(0.99)};
}

double microseconds_since(Clock::time_point start) {
  return std::chrono::duration<double, std::micro>(Clock::now() - start).count();
}

ChannelOptions bench_channel(const std::string& endpoint, ChannelRole role) {
  ChannelOptions options;
  options.endpoint = endpoint;
  options.role = role;
  options.connect_deadline = std::chrono::milliseconds(10000);
  options.receive_deadline = std::chrono::milliseconds(10000);
  return options;
}

// The tool side in a child process: answers every window with a fixed temperature field.
[[noreturn]] void serve_tool(const std::string& endpoint, std::size_t nodes) {
  int code = 0;
  try {
    SolverIdentity me;
    me.solver_name = "bench_tool";
    ToolSession tool(bench_channel(endpoint, ChannelRole::bind), me);
    tool.handshake();
    const InterfaceDefinition ring = mock::ring_interface(nodes);
    tool.send_interface(ring);
    ToolToWorkpiece answer;
    answer.boundary_temperature.assign(nodes, 512.25);
    for (;;) {
      const ToolEvent event = tool.receive_window();
      if (event.kind == ToolEvent::Kind::finish) break;
      answer.window_index = event.window_index;
      tool.send_window_result(answer);
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "bench tool: %s\n", error.what());
    code = 3;
  }
  std::_Exit(code);
}

Stats protocol_round_trips(const std::string& endpoint, std::size_t nodes, int round_trips) {
  const pid_t child = ::fork();
  if (child == 0) serve_tool(endpoint, nodes);
  std::vector<double> samples;
  {
    SolverIdentity me;
    me.solver_name = "bench_workpiece";
    WorkpieceSession workpiece(bench_channel(endpoint, ChannelRole::connect), me);
    workpiece.handshake();
    const InterfaceDefinition ring = workpiece.receive_interface();
    WorkpieceToTool loads = mock::prescribed_loads(0, ring.segment_count(), 1e-5);
    const int warm_up = 200;
    for (int k = 0; k < warm_up + round_trips; ++k) {
      loads.window_index = static_cast<std::uint64_t>(k);
      const auto start = Clock::now();
      workpiece.send_window(loads);
      const ToolToWorkpiece result = workpiece.receive_window_result();
      if (k >= warm_up) samples.push_back(microseconds_since(start));
      if (result.boundary_temperature.size() != nodes) std::abort();
    }
    workpiece.finish();
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  return stats(samples);
}

// The same bytes over bare ZeroMQ PAIR sockets: the transport's own cost.
Stats bare_round_trips(const std::string& endpoint, std::size_t request_bytes,
                       std::size_t reply_bytes, int round_trips) {
  const pid_t child = ::fork();
  if (child == 0) {
    void* context = zmq_ctx_new();
    void* socket = zmq_socket(context, ZMQ_PAIR);
    zmq_bind(socket, endpoint.c_str());
    std::vector<char> reply(reply_bytes, 'r');
    zmq_msg_t message;
    for (;;) {
      zmq_msg_init(&message);
      zmq_msg_recv(&message, socket, 0);
      const bool last = zmq_msg_size(&message) == 1;
      zmq_msg_close(&message);
      if (last) break;
      zmq_send(socket, reply.data(), reply.size(), 0);
    }
    zmq_close(socket);
    zmq_ctx_term(context);
    std::_Exit(0);
  }
  void* context = zmq_ctx_new();
  void* socket = zmq_socket(context, ZMQ_PAIR);
  zmq_connect(socket, endpoint.c_str());
  std::vector<char> request(request_bytes, 'q');
  std::vector<double> samples;
  zmq_msg_t message;
  for (int k = 0; k < 200 + round_trips; ++k) {
    const auto start = Clock::now();
    zmq_send(socket, request.data(), request.size(), 0);
    zmq_msg_init(&message);
    zmq_msg_recv(&message, socket, 0);
    zmq_msg_close(&message);
    if (k >= 200) samples.push_back(microseconds_since(start));
  }
  zmq_send(socket, "x", 1, 0);
  int linger = 1000;
  zmq_setsockopt(socket, ZMQ_LINGER, &linger, sizeof linger);
  zmq_close(socket);
  zmq_ctx_term(context);
  int status = 0;
  ::waitpid(child, &status, 0);
  return stats(samples);
}

// Median time of `body` over many repetitions [us].
template <typename Body>
double median_us(Body&& body) {
  std::vector<double> samples;
  for (int i = 0; i < 2000; ++i) {
    const auto start = Clock::now();
    body();
    samples.push_back(microseconds_since(start));
  }
  return stats(samples).median_us;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t nodes = 2000;
  int round_trips = 5000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--nodes") == 0) nodes = std::strtoul(argv[i + 1], nullptr, 10);
    if (std::strcmp(argv[i], "--round-trips") == 0) round_trips = std::atoi(argv[i + 1]);
  }
  // The codec alone, in process.
  Encoder encoder;
  const WorkpieceToTool loads = mock::prescribed_loads(0, nodes, 1e-5);
  ToolToWorkpiece result;
  result.boundary_temperature.assign(nodes, 512.25);
  const InterfaceSize size{nodes, nodes};
  std::vector<std::byte> loads_bytes, result_bytes;
  {
    const auto a = encoder.workpiece_to_tool(loads);
    loads_bytes.assign(a.begin(), a.end());
    const auto b = encoder.tool_to_workpiece(result);
    result_bytes.assign(b.begin(), b.end());
  }
  std::vector<std::uint64_t> aligned_loads((loads_bytes.size() + 7) / 8),
      aligned_result((result_bytes.size() + 7) / 8);
  std::memcpy(aligned_loads.data(), loads_bytes.data(), loads_bytes.size());
  std::memcpy(aligned_result.data(), result_bytes.data(), result_bytes.size());
  DecodedMessage decoded;
  // Encode as the sessions send: the outgoing checks fused into the copy.
  const double encode_loads = median_us([&] { encoder.checked_workpiece_to_tool(loads, size); });
  const double decode_loads = median_us([&] {
    decode_message({reinterpret_cast<const std::byte*>(aligned_loads.data()), loads_bytes.size()},
                   size, decoded);
  });
  const double encode_result = median_us([&] { encoder.checked_tool_to_workpiece(result, size); });
  const double decode_result = median_us([&] {
    decode_message({reinterpret_cast<const std::byte*>(aligned_result.data()), result_bytes.size()},
                   size, decoded);
  });
  const double codec = encode_loads + decode_loads + encode_result + decode_result;
  std::printf("bench_protocol: %zu boundary nodes; window message %zu B out, %zu B back\n", nodes,
              loads_bytes.size(), result_bytes.size());
  std::printf(
      "codec, median of 2000 [us]: loads: checked encode %.2f, verify+decode %.2f; "
      "result: checked encode %.2f, verify+decode %.2f; per round trip %.2f\n",
      encode_loads, decode_loads, encode_result, decode_result, codec);

  const std::string ipc = "ipc:///tmp/cosim-bench-" + std::to_string(::getpid()) + ".sock";
  const std::string tcp = "tcp://127.0.0.1:" + std::to_string(40000 + ::getpid() % 20000);
  std::printf("%-5s %-9s %14s %12s\n", "link", "path", "median [us]", "p99 [us]");
  for (const auto& [name, endpoint] : {std::pair{"ipc", ipc}, std::pair{"tcp", tcp}}) {
    const Stats bare =
        bare_round_trips(endpoint, loads_bytes.size(), result_bytes.size(), round_trips);
    const Stats full = protocol_round_trips(endpoint, nodes, round_trips);
    std::printf("%-5s %-9s %14.1f %12.1f\n", name, "zeromq", bare.median_us, bare.p99_us);
    std::printf("%-5s %-9s %14.1f %12.1f   (codec %.1f%% of the protocol round trip)\n", name,
                "protocol", full.median_us, full.p99_us, 100.0 * codec / full.median_us);
  }
  return 0;
}
