// The mocked partners: prescribed data, the mock tool's answer formula, the misbehaviours, and
// the two session loops that mock_fem / mock_sph and the in-process tests run.
#include "mock_partner.hpp"

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <thread>
#include <vector>

#include "cosim/core/app.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/cutting_scene.hpp"
#include "cosim/coupling/session.hpp"
#include "cosim/coupling/wire_codec.hpp"

namespace cosim::coupling::mock {
namespace {

using std::chrono::milliseconds;

struct NamedMisbehaviour {
  const char* name;
  Misbehaviour value;
};
constexpr NamedMisbehaviour misbehaviour_table[] = {
    {"none", Misbehaviour::none},
    {"wrong-version", Misbehaviour::wrong_version},
    {"wrong-scene-hash", Misbehaviour::wrong_scene_hash},
    {"wrong-role", Misbehaviour::wrong_role},
    {"silence", Misbehaviour::silence},
    {"slow", Misbehaviour::slow},
    {"die", Misbehaviour::die},
    {"truncated", Misbehaviour::truncated},
    {"corrupt", Misbehaviour::corrupt},
    {"bad-identifier", Misbehaviour::bad_identifier},
    {"wrong-length", Misbehaviour::wrong_length},
    {"nan", Misbehaviour::nan},
    {"skip-window", Misbehaviour::skip_window},
    {"wrong-kind", Misbehaviour::wrong_kind},
    {"clockwise-interface", Misbehaviour::clockwise_interface}};

milliseconds seconds_to_ms(double seconds) {
  return milliseconds(static_cast<long long>(std::llround(seconds * 1000.0)));
}

SolverIdentity identity(const MockOptions& options, const char* name, SolverRole role) {
  SolverIdentity self;
  self.solver_name = name;
  self.solver_version = "1.0";
  self.role = role;
  self.scene_hash = options.scene_hash;
  self.capabilities = {"serial-explicit", "checkpoint"};
  if (options.misbehave == Misbehaviour::wrong_version) self.major = protocol_major + 1;
  if (options.misbehave == Misbehaviour::wrong_scene_hash) self.scene_hash += 1;
  return self;
}

// After misbehaving on purpose: waits for the partner's verdict (an abort, or the connection
// closing) and reports it; the misbehaving mock ends with exit code 3 like any failed partner.
template <typename Session>
int await_verdict(Session& session, milliseconds deadline) {
  Channel& channel = session.channel();
  session.partner_aborted_on_raw_channel();  // whatever comes, send nothing more
  try {
    DecodedMessage message;
    do {  // the partner's own Hello may come first
      const auto bytes = channel.receive(deadline, "the partner's reaction to the misbehaviour");
      decode_message(bytes, {}, message);
    } while (message.kind == MessageKind::hello);
    if (message.kind == MessageKind::control && message.control.kind == ControlKind::abort)
      spdlog::info("the partner refused, as it should: {}", message.control.reason);
    else
      spdlog::error("the partner answered with a {} message instead of refusing",
                    to_string(message.kind));
  } catch (const Error& error) {
    spdlog::info("the partner's reaction: {}", error.what());
  }
  return static_cast<int>(ExitCode::partner_failure);
}

// Sends `bytes` as the misbehaviour says (cut short, garbled root offset, wrong identifier).
void send_spoiled(Channel& channel, std::span<const std::byte> bytes, Misbehaviour how) {
  std::vector<std::byte> copy(bytes.begin(), bytes.end());
  if (how == Misbehaviour::truncated) copy.resize(copy.size() / 2);
  if (how == Misbehaviour::corrupt) std::memset(copy.data(), 0xEE, 4);
  if (how == Misbehaviour::bad_identifier) std::memcpy(copy.data() + 4, "XXXX", 4);
  channel.send(copy);
}

// The misbehaviours that act on one window's message, by either mock: a wrong length cuts
// `short_array` by one, a NaN goes into `nan_array`, a skipped window adds one to the index.
// Returns the exit code when the mock must stop, or -1 to go on normally.
template <typename Session, typename Message>
int misbehave_at_window(Session& session, const MockOptions& options, const SolverIdentity& self,
                        Message message,
                        std::span<const std::byte> (Encoder::*encode)(const Message&),
                        std::vector<double> Message::*short_array,
                        std::vector<double> Message::*nan_array) {
  Encoder encoder;
  Channel& channel = session.channel();
  switch (options.misbehave) {
    case Misbehaviour::silence:
      spdlog::warn("misbehaving: silent from window {}", options.at);
      return await_verdict(session, milliseconds(60000));
    case Misbehaviour::slow:
      spdlog::warn("misbehaving: {} s late with window {}", options.delay, options.at);
      std::this_thread::sleep_for(seconds_to_ms(options.delay));
      return -1;
    case Misbehaviour::die:
      spdlog::warn("misbehaving: dying with SIGKILL at window {}", options.at);
      std::raise(SIGKILL);
      return -1;
    case Misbehaviour::truncated:
    case Misbehaviour::corrupt:
    case Misbehaviour::bad_identifier:
      send_spoiled(channel, (encoder.*encode)(message), options.misbehave);
      break;
    case Misbehaviour::wrong_length:
      (message.*short_array).pop_back();
      channel.send((encoder.*encode)(message));
      break;
    case Misbehaviour::nan:
      (message.*nan_array)[options.at % (message.*nan_array).size()] =
          std::numeric_limits<double>::quiet_NaN();
      channel.send((encoder.*encode)(message));
      break;
    case Misbehaviour::skip_window:
      message.window_index += 1;
      channel.send((encoder.*encode)(message));
      break;
    case Misbehaviour::wrong_kind:
      channel.send(encoder.hello(self));
      break;
    default:
      return -1;
  }
  spdlog::warn("misbehaving: sent a spoiled message at window {}", options.at);
  return await_verdict(session, milliseconds(10000));
}

// The handshake of either mock, or its wrong-role misbehaviour (then the exit code).
template <typename Session>
std::optional<int> greet(Session& session, const SolverIdentity& self, const MockOptions& options,
                         SolverIdentity* partner_out = nullptr) {
  if (options.misbehave == Misbehaviour::wrong_role) {
    SolverIdentity claimed = self;
    claimed.role = self.role == SolverRole::tool ? SolverRole::workpiece : SolverRole::tool;
    Encoder encoder;
    session.channel().send(encoder.hello(claimed));
    spdlog::warn("misbehaving: claimed the {} role in Hello", to_string(claimed.role));
    return await_verdict(session, options.channel.connect_deadline);
  }
  const SolverIdentity partner = session.handshake();
  spdlog::info("partner {} {} (protocol {}.{})", partner.solver_name, partner.solver_version,
               partner.major, partner.minor);
  if (partner_out != nullptr) *partner_out = partner;
  return std::nullopt;
}

template <typename T>
void expect_same(const char* field, std::uint64_t window, std::size_t i, const T& expected,
                 const T& received) {
  if (!(expected == received))
    throw InternalError("mock check failed at window " + std::to_string(window) + ": " + field +
                        "[" + std::to_string(i) + "] expected " + fmt::format("{}", expected) +
                        ", received " + fmt::format("{}", received));
}

template <typename T>
void expect_same_array(const char* field, std::uint64_t window, const std::vector<T>& expected,
                       const std::vector<T>& received) {
  expect_same((std::string(field) + ".length").c_str(), window, 0, expected.size(),
              received.size());
  for (std::size_t i = 0; i < expected.size(); ++i)
    expect_same(field, window, i, expected[i], received[i]);
}

}  // namespace

Misbehaviour parse_misbehaviour(const std::string& name) {
  for (const auto& entry : misbehaviour_table)
    if (name == entry.name) return entry.value;
  throw InputError("--misbehave '" + name + "': expected one of " + misbehaviour_names());
}

const char* misbehaviour_names() {
  return "none, wrong-version, wrong-scene-hash, wrong-role, silence, slow, die, truncated, "
         "corrupt, bad-identifier, wrong-length, nan, skip-window, wrong-kind";
}

InterfaceDefinition ring_interface(std::size_t nodes) {
  InterfaceDefinition ring;
  const double radius = 1e-3;  // [m]
  for (std::size_t j = 0; j < nodes; ++j) {
    const double angle = 2 * std::numbers::pi * static_cast<double>(j) / static_cast<double>(nodes);
    ring.node_ids.push_back(static_cast<std::uint32_t>(1000 + 3 * j));
    ring.node_x.push_back(radius * std::cos(angle));
    ring.node_y.push_back(radius * std::sin(angle));
    ring.segment_nodes.push_back(static_cast<std::uint32_t>(j));
    ring.segment_nodes.push_back(static_cast<std::uint32_t>((j + 1) % nodes));
    ring.segment_may_contact.push_back(j < nodes / 2 ? 1 : 0);
  }
  ring.initial_position[0] = 1.1e-3;
  ring.initial_position[1] = 2.3e-3;
  ring.velocity[0] = -1.7;
  ring.velocity[1] = 0.01;
  ring.initial_temperature = 293.15;
  return ring;
}

WorkpieceToTool prescribed_loads(std::uint64_t window, std::size_t segments, double window_length) {
  WorkpieceToTool loads;
  const double k = static_cast<double>(window);
  loads.window_index = window;
  loads.start_time = k * window_length;
  loads.length = window_length;
  loads.tool_position[0] = 1.1e-3 - 1.7 * (k + 1) * window_length;
  loads.tool_position[1] = 2.3e-3 + 0.01 * (k + 1) * window_length;
  for (std::size_t s = 0; s < segments; ++s) {
    const double x = static_cast<double>(s);
    const double aa = 10.1 + static_cast<double>(s % 7) + 0.25 * k,
                 bb = 9.7 + static_cast<double>(s % 5) + 0.5 * k;
    loads.contact_matrix_aa.push_back(aa);
    loads.contact_matrix_ab.push_back(5.3 + static_cast<double>(s % 3) / 3.0);
    loads.contact_matrix_bb.push_back(bb);
    loads.weighted_temperature_a.push_back(aa * (900.1 + static_cast<double>(s % 11) + 0.1 * k));
    loads.weighted_temperature_b.push_back(bb * (950.3 + static_cast<double>(s % 13) / 7.0));
    loads.friction_heat_a.push_back(1e3 / 3.0 + x + k);
    loads.friction_heat_b.push_back(2e3 / 7.0 + 0.5 * x);
  }
  loads.heat_out_of_workpiece = 1.5e-2 * (k + 1) / 3.0;
  loads.friction_heat_to_tool = 7.5e-3 * (k + 2) / 7.0;
  return loads;
}

ToolToWorkpiece tool_answer(const WorkpieceToTool& loads, const InterfaceDefinition& boundary) {
  const std::size_t nodes = boundary.node_count();
  std::vector<double> load(nodes, 0.0), contact_matrix(nodes, 0.0);
  double friction_power = 0;
  for (std::size_t s = 0; s < boundary.segment_count(); ++s) {
    const std::uint32_t a = boundary.segment_nodes[2 * s], b = boundary.segment_nodes[2 * s + 1];
    load[a] += loads.weighted_temperature_a[s] + 1e-3 * loads.friction_heat_a[s];
    load[b] += loads.weighted_temperature_b[s] + 1e-3 * loads.friction_heat_b[s];
    contact_matrix[a] += loads.contact_matrix_aa[s] + 1e-6 * loads.contact_matrix_ab[s];
    contact_matrix[b] += loads.contact_matrix_bb[s] + 1e-6 * loads.contact_matrix_ab[s];
    friction_power += loads.friction_heat_a[s] + loads.friction_heat_b[s];
  }
  ToolToWorkpiece answer;
  answer.window_index = loads.window_index;
  answer.boundary_temperature.resize(nodes);
  // The steady temperature of a node held by 1 W/(m K) to the initial temperature and by its
  // entries of the contact matrix (summed over its segments) to the workpiece.
  for (std::size_t j = 0; j < nodes; ++j)
    answer.boundary_temperature[j] =
        (boundary.initial_temperature + load[j]) / (1.0 + contact_matrix[j]);
  answer.heat_into_tool =
      loads.heat_out_of_workpiece + loads.friction_heat_to_tool + loads.length * friction_power;
  answer.tool_internal_energy = 1e3 + static_cast<double>(loads.window_index) +
                                1e3 * loads.start_time + loads.tool_position[0] +
                                loads.tool_position[1];
  return answer;
}

// ------------------------------------------------------------------------------ the mock tool

int run_mock_tool(const MockOptions& options) {
  const SolverIdentity self = identity(options, "mock_fem", SolverRole::tool);
  ToolSession session(options.channel, self);
  if (const auto code = greet(session, self, options)) return *code;
  InterfaceDefinition boundary = ring_interface(options.nodes);
  if (options.misbehave == Misbehaviour::clockwise_interface)
    for (std::size_t s = 0; s < boundary.segment_count(); ++s)
      std::swap(boundary.segment_nodes[2 * s], boundary.segment_nodes[2 * s + 1]);
  session.send_interface(boundary);
  for (;;) {
    ToolEvent event = session.receive_window();
    if (event.kind == ToolEvent::Kind::finish) {
      spdlog::info("finished after {} windows", event.window_index);
      return 0;
    }
    if (event.kind == ToolEvent::Kind::checkpoint) {
      spdlog::info("checkpoint before window {}", event.window_index);
      session.confirm_checkpoint();
      continue;
    }
    ToolToWorkpiece answer = tool_answer(event.window, boundary);
    if (event.window_index == options.at) {
      const int code = misbehave_at_window(
          session, options, self, answer, &Encoder::tool_to_workpiece,
          &ToolToWorkpiece::boundary_temperature, &ToolToWorkpiece::boundary_temperature);
      if (code >= 0) return code;
    }
    session.send_window_result(answer);
  }
}

// ------------------------------------------------------------------------- the mock workpiece

int run_mock_workpiece(const MockOptions& options) {
  const SolverIdentity self = identity(options, "mock_sph", SolverRole::workpiece);
  WorkpieceSession session(options.channel, self);
  SolverIdentity partner;
  if (const auto code = greet(session, self, options, &partner)) return *code;
  const InterfaceDefinition boundary = session.receive_interface();
  // Against mock_fem every value is known: the ring it serves and its answer formula. Against
  // another tool (fem_solver) only the protocol's own checks apply.
  const bool check_values = partner.solver_name == "mock_fem";
  if (!check_values)
    spdlog::info("the partner is not mock_fem: the replies are not checked against the formula");
  const InterfaceDefinition expected = check_values ? ring_interface(options.nodes) : boundary;
  expect_same_array("interface.node_ids", 0, expected.node_ids, boundary.node_ids);
  expect_same_array("interface.node_x", 0, expected.node_x, boundary.node_x);
  expect_same_array("interface.node_y", 0, expected.node_y, boundary.node_y);
  expect_same_array("interface.segment_nodes", 0, expected.segment_nodes, boundary.segment_nodes);
  expect_same_array("interface.segment_may_contact", 0, expected.segment_may_contact,
                    boundary.segment_may_contact);
  for (int i = 0; i < 2; ++i) {
    expect_same("interface.initial_position", 0, i, expected.initial_position[i],
                boundary.initial_position[i]);
    expect_same("interface.velocity", 0, i, expected.velocity[i], boundary.velocity[i]);
  }
  expect_same("interface.initial_temperature", 0, 0, expected.initial_temperature,
              boundary.initial_temperature);

  std::ofstream csv;
  if (!options.out.empty()) {
    std::filesystem::create_directories(options.out);
    csv.open(options.out + "/windows.csv");
    if (!csv) throw InputError("cannot write '" + options.out + "/windows.csv'");
    csv << "window_index,start_time [s],heat_into_tool [J/m],tool_internal_energy [J/m],"
           "boundary_temperature_0 [K]\n";
  }
  for (std::uint64_t k = 0; k < options.windows; ++k) {
    if (options.checkpoint_every != 0 && k != 0 && k % options.checkpoint_every == 0)
      session.request_checkpoint();
    if (options.step_delay > 0) std::this_thread::sleep_for(seconds_to_ms(options.step_delay));
    const WorkpieceToTool loads =
        prescribed_loads(k, boundary.segment_count(), options.window_length);
    if (k == options.at) {
      const int code = misbehave_at_window(
          session, options, self, loads, &Encoder::workpiece_to_tool,
          &WorkpieceToTool::contact_matrix_bb, &WorkpieceToTool::weighted_temperature_a);
      if (code >= 0) return code;
    }
    session.send_window(loads);
    const ToolToWorkpiece result = session.receive_window_result();
    const ToolToWorkpiece wanted = check_values ? tool_answer(loads, expected) : result;
    expect_same("result.window_index", k, 0, wanted.window_index, result.window_index);
    expect_same_array("result.boundary_temperature", k, wanted.boundary_temperature,
                      result.boundary_temperature);
    expect_same("result.heat_into_tool", k, 0, wanted.heat_into_tool, result.heat_into_tool);
    expect_same("result.tool_internal_energy", k, 0, wanted.tool_internal_energy,
                result.tool_internal_energy);
    if (csv.is_open())
      csv << k << ','
          << fmt::format("{:.17g},{:.17g},{:.17g},{:.17g}", loads.start_time, result.heat_into_tool,
                         result.tool_internal_energy, result.boundary_temperature[0])
          << std::endl;
  }
  session.finish();
  spdlog::info("{} windows of {} boundary nodes exchanged{}", options.windows,
               boundary.node_count(), check_values ? ", every value checked" : "");
  return 0;
}

// --------------------------------------------------------------------------- command lines

void add_command_line(CLI::App& app, MockOptions& o, ChannelCommandLine& c) {
  app.add_option("--endpoint", c.endpoint, "ipc:///path.sock or tcp://host:port");
  app.add_option("--scene", c.scene_file,
                 "scene file: its canonical hash, and [coupling.channel] when present");
  app.add_flag("--bind", c.bind, "bind the endpoint (default for mock_fem)");
  app.add_flag("--connect", c.connect, "connect to the endpoint (default for mock_sph)");
  app.add_option("--connect-deadline", c.connect_deadline, "time for the partner to appear [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--receive-deadline", c.receive_deadline, "deadline of every later receive [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--heartbeat-interval", c.heartbeat_interval, "ZeroMQ heartbeat interval [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--heartbeat-timeout", c.heartbeat_timeout, "ZeroMQ heartbeat timeout [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--curve-secret-key", c.curve_secret_key_file, "CURVE: our secret key file");
  app.add_option("--curve-partner-key", c.curve_partner_public_key_file,
                 "CURVE: the partner's public key file");
  app.add_option("--set", c.overrides, "KEY=VALUE scene override (as the solvers take it)");
  app.add_option("--backend", c.backend, "accepted for the launcher; the mocks compute nothing");
  app.add_option("--scene-hash", o.scene_hash, "scene hash to claim when no --scene is given");
  app.add_option("--nodes", o.nodes, "boundary nodes of the ring interface")
      ->check(CLI::Range(3, 10000000));
  app.add_option("--windows", o.windows, "windows to run (mock_sph)");
  app.add_option("--window-length", o.window_length, "window length [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--checkpoint-every", o.checkpoint_every,
                 "checkpoint request every k windows (mock_sph)");
  app.add_option("--step-delay", o.step_delay, "pause per window [s] (mock_sph)")
      ->check(CLI::NonNegativeNumber);
  app.add_option_function<std::string>(
      "--misbehave", [&o](const std::string& name) { o.misbehave = parse_misbehaviour(name); },
      std::string("one of: ") + misbehaviour_names());
  app.add_option("--at", o.at, "window index of the misbehaviour");
  app.add_option("--delay", o.delay, "delay of --misbehave slow [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out", o.out, "folder for windows.csv (mock_sph)");
}

void finish_command_line(MockOptions& o, const ChannelCommandLine& c, ChannelRole default_role) {
  if (c.bind && c.connect) throw InputError("--bind and --connect exclude each other");
  const ChannelRole role = c.bind      ? ChannelRole::bind
                           : c.connect ? ChannelRole::connect
                                       : default_role;
  if (!c.scene_file.empty()) {
    Scene scene = Scene::from_file(c.scene_file);
    for (const auto& assignment : c.overrides) scene.apply_override(assignment);
    derive_cutting_scene(scene);  // the solvers hash a cutting scene with its derived keys
    o.scene_hash = scene.canonical_hash();
    if (const auto coupling = scene.root().optional_section(keys::coupling::table)) {
      if (const auto channel = coupling->optional_section(keys::coupling::channel_table))
        o.channel = channel_options_from_scene(*channel, role);
    }
  }
  if (!c.endpoint.empty()) {
    o.channel.endpoint = c.endpoint;
    o.channel.address_named_by_scene = false;
  }
  if (o.channel.endpoint.empty())
    throw InputError("no endpoint: give --endpoint or a scene with [coupling.channel] endpoint");
  if (c.connect_deadline > 0) o.channel.connect_deadline = seconds_to_ms(c.connect_deadline);
  if (c.receive_deadline > 0) o.channel.receive_deadline = seconds_to_ms(c.receive_deadline);
  if (c.heartbeat_interval > 0) o.channel.heartbeat_interval = seconds_to_ms(c.heartbeat_interval);
  if (c.heartbeat_timeout > 0) o.channel.heartbeat_timeout = seconds_to_ms(c.heartbeat_timeout);
  if (!c.curve_secret_key_file.empty() || !c.curve_partner_public_key_file.empty()) {
    if (c.curve_secret_key_file.empty() || c.curve_partner_public_key_file.empty())
      throw InputError("CURVE needs both --curve-secret-key and --curve-partner-key");
    o.channel.curve = CurveKeys{c.curve_secret_key_file, c.curve_partner_public_key_file};
  }
  o.channel.role = role;
  check_endpoint_security(o.channel);
}

int mock_main(int argc, char** argv, bool tool) {
  const std::string program = tool ? "mock_fem" : "mock_sph";
  return run_guarded(program, [&] {
    CLI::App app{tool ? "mock_fem: serves a ring-shaped tool boundary and answers every coupling "
                        "window by a known formula of the received loads (binds by default)"
                      : "mock_sph: sends prescribed loads for --windows coupling windows and "
                        "checks every value of the tool's replies (connects by default)"};
    MockOptions options;
    ChannelCommandLine channel;
    std::string log_level = "info";
    add_command_line(app, options, channel);
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
    if (const auto stop = parse_command_line(app, argc, argv)) return *stop;
    setup_logging(program, log_level);
    finish_command_line(options, channel, tool ? ChannelRole::bind : ChannelRole::connect);
    return tool ? run_mock_tool(options) : run_mock_workpiece(options);
  });
}

}  // namespace cosim::coupling::mock
