// The channel's security rules and scene options, the sessions' state machine, and an
// in-process run (the mock tool in a thread against a workpiece session checked here).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <thread>

#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/coupling/session.hpp"
#include "cosim/coupling/wire_codec.hpp"
#include "mock_partner.hpp"

namespace cosim::coupling {
namespace {

using std::chrono::milliseconds;

ChannelOptions options_for(const std::string& endpoint, ChannelRole role) {
  ChannelOptions options;
  options.endpoint = endpoint;
  options.role = role;
  options.connect_deadline = milliseconds(3000);
  options.receive_deadline = milliseconds(2000);
  return options;
}

std::string unique_ipc(const char* name) {
  return "ipc:///tmp/cosim-test-" + std::to_string(::getpid()) + "-" + name + ".sock";
}

TEST(ChannelSecurity, LoopbackAndIpcAreAllowed) {
  for (const char* endpoint :
       {"ipc:///tmp/x.sock", "tcp://127.0.0.1:5555", "tcp://localhost:80", "tcp://[::1]:5555"})
    for (const auto role : {ChannelRole::bind, ChannelRole::connect})
      EXPECT_NO_THROW(check_endpoint_security(options_for(endpoint, role))) << endpoint;
}

TEST(ChannelSecurity, AHostNameThatBeginsWith127IsNotLoopback) {
  for (const char* endpoint : {"tcp://127.example.org:5555", "tcp://127.0.0.1.example.org:5555"})
    EXPECT_THROW(check_endpoint_security(options_for(endpoint, ChannelRole::connect)), InputError)
        << endpoint;
}

TEST(ChannelSecurity, MalformedEndpointsAreBadInput) {
  for (const char* endpoint :
       {"", "ipc://relative.sock", "tcp://127.0.0.1", "tcp://127.0.0.1:0", "tcp://127.0.0.1:99999",
        "tcp://:5555", "inproc://x", "udp://127.0.0.1:5"}) {
    try {
      check_endpoint_security(options_for(endpoint, ChannelRole::bind));
      ADD_FAILURE() << "accepted " << endpoint;
    } catch (const InputError& error) {
      EXPECT_EQ(error.exit_code(), 2);
    }
  }
}

TEST(ChannelSecurity, ListeningOnAllInterfacesWithoutCurveIsRefused) {
  for (const char* endpoint : {"tcp://*:5555", "tcp://0.0.0.0:5555", "tcp://[::]:5555"}) {
    auto options = options_for(endpoint, ChannelRole::bind);
    options.address_named_by_scene = true;  // even when the scene says so
    try {
      check_endpoint_security(options);
      ADD_FAILURE() << "accepted " << endpoint;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("all interfaces without CURVE"), std::string::npos)
          << error.what();
    }
    options.curve = CurveKeys{"a.key", "b.pub"};
    EXPECT_NO_THROW(check_endpoint_security(options));
    options.address_named_by_scene = false;  // CURVE, but the address came from a command line
    EXPECT_THROW(check_endpoint_security(options), InputError);
  }
}

TEST(ChannelSecurity, OffMachineNeedsTheSceneAndCurve) {
  auto options = options_for("tcp://10.1.2.3:5555", ChannelRole::connect);
  EXPECT_THROW(check_endpoint_security(options), InputError);  // not named by the scene
  options.address_named_by_scene = true;
  EXPECT_THROW(check_endpoint_security(options), InputError);  // no CURVE
  options.curve = CurveKeys{"a.key", "b.pub"};
  EXPECT_NO_THROW(check_endpoint_security(options));
}

TEST(ChannelOptionsFromScene, ReadsEveryKeyWithUnits) {
  const Scene scene = Scene::from_string(
      "[coupling.channel]\nendpoint = \"tcp://127.0.0.1:6000\"\nconnect_deadline = 12.5\n"
      "receive_deadline = 0.75\nheartbeat_interval = 0.2\nheartbeat_timeout = 1.5\n"
      "max_message_bytes = 1048576\n",
      "channel.toml");
  const auto options = channel_options_from_scene(
      scene.root().section("coupling").section("channel"), ChannelRole::connect);
  EXPECT_NO_THROW(scene.check_all_keys_known());
  EXPECT_EQ(options.endpoint, "tcp://127.0.0.1:6000");
  EXPECT_EQ(options.role, ChannelRole::connect);
  EXPECT_EQ(options.connect_deadline, milliseconds(12500));
  EXPECT_EQ(options.receive_deadline, milliseconds(750));
  EXPECT_EQ(options.heartbeat_interval, milliseconds(200));
  EXPECT_EQ(options.heartbeat_timeout, milliseconds(1500));
  EXPECT_EQ(options.max_message_bytes, 1048576);
  EXPECT_TRUE(options.address_named_by_scene);
  EXPECT_FALSE(options.curve.has_value());
}

TEST(ChannelOptionsFromScene, RefusesWildcardWithFileAndLine) {
  const Scene scene =
      Scene::from_string("[coupling.channel]\nendpoint = \"tcp://0.0.0.0:6000\"\n", "open.toml");
  try {
    channel_options_from_scene(scene.root().section("coupling").section("channel"),
                               ChannelRole::bind);
    FAIL() << "accepted a wildcard endpoint without CURVE";
  } catch (const InputError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("open.toml:2"), std::string::npos) << what;
    EXPECT_NE(what.find("all interfaces"), std::string::npos) << what;
  }
}

TEST(ChannelCurve, BadKeyFileIsBadInput) {
  const std::string file = "/tmp/cosim-test-" + std::to_string(::getpid()) + "-bad.key";
  {
    std::FILE* f = std::fopen(file.c_str(), "w");
    std::fputs("not a key\n", f);
    std::fclose(f);
  }
  auto options = options_for(unique_ipc("badkey"), ChannelRole::bind);
  options.curve = CurveKeys{file, file};
  EXPECT_THROW(Channel channel(options), InputError);
  std::filesystem::remove(file);
}

// The deadline of a timeout in engineering notation with its unit, whatever its size.
TEST(ProtocolErrors, ATimeoutNamesItsDeadlineWithItsUnit) {
  const auto text = [](long long ms) {
    return std::string(PartnerTimeout("a reply", milliseconds(ms), "nothing").what());
  };
  EXPECT_NE(text(5).find("waited 5.000 ms (the deadline) for a reply"), std::string::npos)
      << text(5);
  EXPECT_NE(text(500).find("waited 500.0 ms"), std::string::npos) << text(500);
  EXPECT_NE(text(1000).find("waited 1.000 s"), std::string::npos) << text(1000);
  EXPECT_NE(text(120000).find("waited 120.0 s"), std::string::npos) << text(120000);
}

// The workpiece side, checked here against values computed independently of the mock tool:
// node j of the ring closes segment j-1 (as its node b) and opens segment j (as its node a).
void expect_ring_answer(const WorkpieceToTool& loads, const InterfaceDefinition& ring,
                        const ToolToWorkpiece& result) {
  const std::size_t n = ring.node_count();
  ASSERT_EQ(result.boundary_temperature.size(), n);
  double friction = 0;
  for (std::size_t j = 0; j < n; ++j)
    friction += loads.friction_heat_a[j] + loads.friction_heat_b[j];
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t before = (j + n - 1) % n;
    const double load = loads.weighted_temperature_a[j] + 1e-3 * loads.friction_heat_a[j] +
                        loads.weighted_temperature_b[before] + 1e-3 * loads.friction_heat_b[before];
    const double contact_matrix = loads.contact_matrix_aa[j] + 1e-6 * loads.contact_matrix_ab[j] +
                                  loads.contact_matrix_bb[before] +
                                  1e-6 * loads.contact_matrix_ab[before];
    const double expected = (ring.initial_temperature + load) / (1.0 + contact_matrix);
    EXPECT_NEAR(result.boundary_temperature[j], expected, 1e-12 * expected) << "node " << j;
  }
  EXPECT_NEAR(result.heat_into_tool,
              loads.heat_out_of_workpiece + loads.friction_heat_to_tool + loads.length * friction,
              1e-12 * std::abs(result.heat_into_tool));
  EXPECT_DOUBLE_EQ(result.tool_internal_energy,
                   1e3 + static_cast<double>(loads.window_index) + 1e3 * loads.start_time +
                       loads.tool_position[0] + loads.tool_position[1]);
}

TEST(InProcessSession, ManyWindowsWithCheckpointsAgainstTheMockTool) {
  mock::MockOptions tool_options;
  tool_options.channel = options_for(unique_ipc("inproc"), ChannelRole::bind);
  tool_options.nodes = 500;
  int tool_exit = -1;
  std::thread tool([&] { tool_exit = mock::run_mock_tool(tool_options); });

  SolverIdentity me;
  me.solver_name = "test";
  me.scene_hash = tool_options.scene_hash;
  WorkpieceSession session(options_for(tool_options.channel.endpoint, ChannelRole::connect), me);
  const SolverIdentity partner = session.handshake();
  EXPECT_EQ(partner.solver_name, "mock_fem");
  EXPECT_EQ(partner.role, SolverRole::tool);
  EXPECT_EQ(partner.major, protocol_major);
  const InterfaceDefinition ring = session.receive_interface();
  ASSERT_EQ(ring.node_count(), 500u);
  // The ring itself, from its definition: every node on the 1 mm circle, counter-clockwise.
  for (std::size_t j = 0; j < 500; ++j) {
    EXPECT_NEAR(std::hypot(ring.node_x[j], ring.node_y[j]), 1e-3, 1e-15);
    EXPECT_EQ(ring.segment_nodes[2 * j + 1], (j + 1) % 500);
  }
  for (std::uint64_t k = 0; k < 60; ++k) {
    if (k == 20 || k == 40) session.request_checkpoint();
    const WorkpieceToTool loads = mock::prescribed_loads(k, ring.segment_count(), 1e-5);
    session.send_window(loads);
    const ToolToWorkpiece result = session.receive_window_result();
    EXPECT_EQ(result.window_index, k);
    expect_ring_answer(loads, ring, result);
  }
  session.finish();
  tool.join();
  EXPECT_EQ(tool_exit, 0);
}

TEST(InProcessSession, CallsOutOfOrderAndOwnNaNAreTypedErrors) {
  mock::MockOptions tool_options;
  tool_options.channel = options_for(unique_ipc("order"), ChannelRole::bind);
  tool_options.nodes = 16;
  std::thread tool([&] {
    try {
      mock::run_mock_tool(tool_options);
    } catch (const PartnerError&) {  // our abort ends it
    }
  });
  SolverIdentity me;
  me.scene_hash = tool_options.scene_hash;
  WorkpieceSession session(options_for(tool_options.channel.endpoint, ChannelRole::connect), me);
  EXPECT_THROW(session.receive_interface(), InternalError);  // before the handshake
  session.handshake();
  const InterfaceDefinition ring = session.receive_interface();
  EXPECT_THROW(session.receive_window_result(), InternalError);  // no window sent yet
  WorkpieceToTool loads = mock::prescribed_loads(1, ring.segment_count(), 1e-5);
  EXPECT_THROW(session.send_window(loads), InternalError);  // window 1 before window 0
  loads = mock::prescribed_loads(0, ring.segment_count(), 1e-5);
  loads.contact_matrix_aa[3] = std::numeric_limits<double>::quiet_NaN();
  try {
    session.send_window(loads);
    ADD_FAILURE() << "sent a NaN";
  } catch (const NumericalError& error) {  // our own NaN: exit code 4, and the tool is told
    EXPECT_EQ(error.exit_code(), 4);
    EXPECT_NE(std::string(error.what()).find("window.contact_matrix_aa[3]"), std::string::npos);
  }
  tool.join();
}

}  // namespace
}  // namespace cosim::coupling
