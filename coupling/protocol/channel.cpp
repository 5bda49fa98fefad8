// The ZeroMQ PAIR channel: endpoint security rules, CURVE keys, heartbeats, a socket monitor for
// partner loss, receives with deadlines into aligned memory, and clean-up of ipc socket files.
#include "cosim/coupling/channel.hpp"

#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <zmq.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/input_file.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/protocol_errors.hpp"
#include "ipc_socket_file.hpp"

namespace cosim::coupling {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct ParsedEndpoint {
  bool ipc = false;
  std::string path;  // ipc
  std::string host;  // tcp
  int port = 0;
};

ParsedEndpoint parse_endpoint(const std::string& endpoint) {
  ParsedEndpoint parsed;
  auto bad = [&](const std::string& why) -> InputError {
    return InputError("coupling endpoint '" + endpoint + "': " + why +
                      " (expected ipc:///absolute/path.sock or tcp://host:port)");
  };
  if (endpoint.rfind("ipc://", 0) == 0) {
    parsed.ipc = true;
    parsed.path = endpoint.substr(6);
    if (parsed.path.empty() || parsed.path[0] != '/') throw bad("the ipc path must be absolute");
    if (parsed.path.size() >= sizeof(sockaddr_un::sun_path))
      throw bad("the ipc path is longer than " + std::to_string(sizeof(sockaddr_un::sun_path) - 1) +
                " characters");
    return parsed;
  }
  if (endpoint.rfind("tcp://", 0) != 0) throw bad("only ipc:// and tcp:// are supported");
  const std::string rest = endpoint.substr(6);
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) throw bad("missing host or port");
  parsed.host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }))
    throw bad("the port must be a number");
  parsed.port = std::stoi(port);
  if (parsed.port < 1 || parsed.port > 65535) throw bad("the port must be in [1, 65535]");
  return parsed;
}

// 127.d.d.d (digits and dots only: not a host name that begins with "127."), localhost, ::1.
bool is_loopback(const std::string& host) {
  const bool dotted_127 = host.rfind("127.", 0) == 0 &&
                          std::count(host.begin(), host.end(), '.') == 3 &&
                          std::all_of(host.begin(), host.end(),
                                      [](char c) { return c == '.' || (c >= '0' && c <= '9'); });
  return host == "localhost" || host == "::1" || host == "[::1]" || dotted_127;
}

// The address ZeroMQ is given: localhost as 127.0.0.1 (ZeroMQ binds to interfaces and addresses,
// not host names), IPv6 literals in brackets; `ipv6`: whether the socket needs ZMQ_IPV6.
std::string zmq_address(const std::string& endpoint, const ParsedEndpoint& parsed, bool& ipv6) {
  ipv6 = false;
  if (parsed.ipc) return endpoint;
  std::string host = parsed.host;
  if (host == "localhost") host = "127.0.0.1";
  if (host.find(':') != std::string::npos && host.front() != '[') host = "[" + host + "]";
  ipv6 = host.front() == '[';
  return "tcp://" + host + ":" + std::to_string(parsed.port);
}
bool is_wildcard(const std::string& host) {
  return host == "*" || host == "0.0.0.0" || host == "::" || host == "[::]";
}

// A Z85 key file: 40 printable characters, surrounding whitespace ignored; a regular file of at
// most 4 KiB (not a FIFO, which would block); a secret key readable by its owner only.
std::string read_key_file(const std::string& file, const char* what) {
  const std::string kind = "CURVE " + std::string(what) + " file";
  std::string key = read_input_file(file, 4096, kind);  // a regular file: its mode is known
  struct stat info {};
  if (std::string(what) == "secret key" && ::stat(file.c_str(), &info) == 0 &&
      (info.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", unsigned(info.st_mode & 07777));
    throw InputError("the CURVE secret key file '" + file + "' has mode " + mode +
                     ": others may read it; make it the owner's only (chmod 600 '" + file + "')");
  }
  key.erase(std::remove_if(key.begin(), key.end(), [](unsigned char c) { return std::isspace(c); }),
            key.end());
  std::uint8_t binary[32];
  if (key.size() != 40 || zmq_z85_decode(binary, key.c_str()) == nullptr)
    throw InputError("the CURVE " + std::string(what) + " file '" + file +
                     "' does not hold a 40-character Z85 key (write keys with coupling_keygen)");
  return key;
}

void set_int(void* socket, int option, int value) {
  if (zmq_setsockopt(socket, option, &value, sizeof value) != 0)
    throw InternalError(std::string("zmq_setsockopt: ") + zmq_strerror(zmq_errno()));
}

std::atomic<int> monitor_counter{0};

}  // namespace

void check_endpoint_security(const ChannelOptions& options) {
  const ParsedEndpoint parsed = parse_endpoint(options.endpoint);
  if (parsed.ipc) return;  // a local socket file: protected by file permissions
  const bool curve = options.curve.has_value();
  if (is_wildcard(parsed.host)) {
    if (options.role == ChannelRole::connect)
      throw InputError("coupling endpoint '" + options.endpoint +
                       "': cannot connect to a wildcard address; name the partner's host");
    if (!curve || !options.address_named_by_scene)
      throw InputError("coupling endpoint '" + options.endpoint +
                       "' would listen on all interfaces" +
                       (curve ? std::string(" but the scene does not name it")
                              : std::string(" without CURVE encryption")) +
                       ": refused; bind to 127.0.0.1, or name the address in the scene's "
                       "[coupling.channel] endpoint together with curve_secret_key_file and "
                       "curve_partner_public_key_file");
    return;
  }
  if (is_loopback(parsed.host)) return;
  if (!options.address_named_by_scene)
    throw InputError("coupling endpoint '" + options.endpoint +
                     "' leaves this machine but the scene does not name that address: refused; "
                     "use 127.0.0.1 or set [coupling.channel] endpoint in the scene");
  if (!curve)
    throw InputError("coupling endpoint '" + options.endpoint +
                     "' leaves this machine without CURVE encryption: refused; set "
                     "curve_secret_key_file and curve_partner_public_key_file in "
                     "[coupling.channel]");
}

std::chrono::milliseconds window_receive_deadline(double sph_steps_per_window,
                                                  double fem_steps_per_window) {
  const double seconds =
      std::min(86400.0, std::max(5.0, 0.02 * (sph_steps_per_window + fem_steps_per_window)));
  return milliseconds(static_cast<long long>(seconds * 1000.0 + 0.5));
}

ChannelOptions channel_options_from_scene(const SceneSection& channel, ChannelRole role) {
  ChannelOptions options;
  options.role = role;
  // The endpoint may come from the command line instead (the launcher's private one); the other
  // keys of the table apply either way.
  namespace k = keys::channel;
  options.endpoint = channel.string(k::endpoint);
  options.address_named_by_scene = !options.endpoint.empty();
  auto seconds = [&](const keys::NumberKey& key) {
    return milliseconds(static_cast<long long>(channel.number(key) * 1000.0 + 0.5));
  };
  options.connect_deadline = seconds(k::connect_deadline);
  options.receive_deadline_from_scene = channel.has(k::receive_deadline);
  options.receive_deadline = seconds(k::receive_deadline);
  options.heartbeat_interval = seconds(k::heartbeat_interval);
  options.heartbeat_timeout = seconds(k::heartbeat_timeout);
  options.max_message_bytes = channel.integer(k::max_message_bytes);
  const bool has_secret = channel.has(k::curve_secret_key_file);
  const bool has_partner = channel.has(k::curve_partner_public_key_file);
  if (has_secret || has_partner) {
    if (!has_secret || !has_partner)
      channel.fail(has_secret ? "curve_partner_public_key_file" : "curve_secret_key_file",
                   "CURVE needs both curve_secret_key_file and curve_partner_public_key_file");
    options.curve = CurveKeys{channel.string(k::curve_secret_key_file),
                              channel.string(k::curve_partner_public_key_file)};
  }
  if (options.endpoint.empty()) return options;
  try {
    check_endpoint_security(options);
  } catch (const InputError& error) {
    channel.fail("endpoint", error.what());
  }
  return options;
}

// --------------------------------------------------------------------------------- channel

struct Channel::State {
  void* context = nullptr;
  void* socket = nullptr;
  void* monitor = nullptr;
  zmq_msg_t message;
  bool message_open = false;
  std::vector<std::uint64_t> aligned;
  ParsedEndpoint endpoint;
  std::string endpoint_text;
  // A connecting side of an ipc endpoint connects once the socket file is there and has passed
  // ipc::check_socket_file (ZeroMQ would connect to whatever appears at the path, retrying).
  bool connect_pending = false;
  std::string address;  // what ZeroMQ connects to
  int partner_fd = -1;  // the fd of the first connection whose ZMTP handshake succeeded
  int last_fd = -1;     // the fd of the latest connection made
  bool partner_lost = false;
  std::string handshake_failure;
  bool handshake_failure_logged = false;
  // ZAP (CURVE client authentication) on the binding side.
  std::thread zap_thread;
  std::atomic<bool> zap_stop{false};
  std::string allowed_client_key;  // Z85

  ~State() {
    if (message_open) zmq_msg_close(&message);
    // Stop the monitor and read its last events before closing: libzmq 4.3.4 leaks event
    // messages still queued towards a monitor socket that is closed first.
    if (socket != nullptr && monitor != nullptr) {
      zmq_socket_monitor(socket, nullptr, 0);
      drain_monitor();
    }
    if (monitor != nullptr) zmq_close(monitor);
    if (socket != nullptr) zmq_close(socket);
    zap_stop = true;
    if (zap_thread.joinable()) zap_thread.join();
    if (context != nullptr) zmq_ctx_term(context);
    // A binding socket removes its own file; a file of ours whose listener was killed is removed
    // here (a side that never connected, or refused the file, leaves it alone). A partner that
    // just died may close its connection a moment before its listening socket, so after a lost
    // connection the check is repeated for up to 0.2 s.
    if (endpoint.ipc && !connect_pending) {
      const int attempts = partner_lost ? 20 : 1;
      for (int attempt = 0; attempt < attempts; ++attempt) {
        if (ipc::remove_if_stale_and_ours(endpoint.path)) break;
        if (attempt + 1 < attempts) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
  }

  // Connects a pending ipc side once its socket file is there and passes the checks; false while
  // there is none. Throws InputError for a socket the rules refuse.
  bool connect_if_present() {
    if (!connect_pending) return true;
    if (ipc::check_socket_file(endpoint_text, endpoint.path, ChannelRole::connect) ==
        ipc::Found::nothing)
      return false;
    if (zmq_connect(socket, address.c_str()) != 0)
      throw InputError("cannot connect the coupling endpoint '" + endpoint_text +
                       "': " + zmq_strerror(zmq_errno()));
    connect_pending = false;
    return true;
  }

  // Waits until a pending ipc side has connected (its socket file checked), until `end`.
  void wait_for_socket_file(Clock::time_point end, milliseconds deadline) {
    while (!connect_if_present()) {
      if (Clock::now() >= end)
        throw PartnerTimeout("a partner to connect to " + endpoint_text, deadline,
                             "the partner never connected (no socket file " + endpoint.path + ")");
      throw_if_stop_requested(("while waiting for the socket file " + endpoint.path).c_str());
      std::this_thread::sleep_for(milliseconds(10));
    }
  }

  void drain_monitor() {
    for (;;) {
      zmq_msg_t frame;
      zmq_msg_init(&frame);
      if (zmq_msg_recv(&frame, monitor, ZMQ_DONTWAIT) < 0) {
        zmq_msg_close(&frame);
        return;
      }
      std::uint16_t event = 0;
      std::uint32_t value = 0;
      if (zmq_msg_size(&frame) >= 6) {
        std::memcpy(&event, zmq_msg_data(&frame), 2);
        std::memcpy(&value, static_cast<char*>(zmq_msg_data(&frame)) + 2, 4);
      }
      const bool more = zmq_msg_more(&frame);
      zmq_msg_close(&frame);
      while (more) {  // the endpoint frame
        zmq_msg_t rest;
        zmq_msg_init(&rest);
        const int rc = zmq_msg_recv(&rest, monitor, 0);
        const bool again = rc >= 0 && zmq_msg_more(&rest);
        zmq_msg_close(&rest);
        if (!again) break;
      }
      const int fd = static_cast<int>(value);
      // CONNECTED / ACCEPTED carry the connection's fd; HANDSHAKE_SUCCEEDED (value 0) follows.
      if (event == ZMQ_EVENT_CONNECTED || event == ZMQ_EVENT_ACCEPTED) last_fd = fd;
      if (event == ZMQ_EVENT_HANDSHAKE_SUCCEEDED && partner_fd < 0) partner_fd = last_fd;
      if (event == ZMQ_EVENT_DISCONNECTED && partner_fd >= 0 && fd == partner_fd)
        partner_lost = true;
      if (event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
        handshake_failure = "the CURVE keys were not accepted (authentication failed, ZAP status " +
                            std::to_string(value) + ")";
      if (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL ||
          event == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL)
        if (handshake_failure.empty())
          handshake_failure =
              "the ZeroMQ security handshake failed (CURVE keys or mechanism differ)";
    }
  }

  // Serves ZAP requests on `zap` (bound before the data socket, so no client slips in first).
  void run_zap(void* zap) {
    std::uint8_t allowed[32];
    zmq_z85_decode(allowed, allowed_client_key.c_str());
    while (!zap_stop.load()) {
      zmq_pollitem_t item{zap, 0, ZMQ_POLLIN, 0};
      if (zmq_poll(&item, 1, 100) <= 0) continue;
      std::vector<std::string> frames;
      for (;;) {
        zmq_msg_t frame;
        zmq_msg_init(&frame);
        if (zmq_msg_recv(&frame, zap, 0) < 0) {
          zmq_msg_close(&frame);
          break;
        }
        frames.emplace_back(static_cast<char*>(zmq_msg_data(&frame)), zmq_msg_size(&frame));
        const bool more = zmq_msg_more(&frame);
        zmq_msg_close(&frame);
        if (!more) break;
      }
      // version, request id, domain, address, routing id, mechanism, credentials...
      const bool ok = frames.size() >= 7 && frames[5] == "CURVE" && frames[6].size() == 32 &&
                      std::memcmp(frames[6].data(), allowed, 32) == 0;
      const std::string reply[] = {"1.0",
                                   frames.size() > 1 ? frames[1] : "",
                                   ok ? "200" : "400",
                                   ok ? "OK" : "client key not allowed",
                                   "",
                                   ""};
      for (int i = 0; i < 6; ++i)
        zmq_send(zap, reply[i].data(), reply[i].size(), i < 5 ? ZMQ_SNDMORE : 0);
    }
    zmq_close(zap);
  }
};

Channel::Channel(ChannelOptions options)
    : options_(std::move(options)), state_(std::make_unique<State>()) {
  check_endpoint_security(options_);
  auto& s = *state_;
  s.endpoint = parse_endpoint(options_.endpoint);
  s.context = zmq_ctx_new();
  s.socket = zmq_socket(s.context, ZMQ_PAIR);
  set_int(s.socket, ZMQ_LINGER, 0);
  set_int(s.socket, ZMQ_HEARTBEAT_IVL, static_cast<int>(options_.heartbeat_interval.count()));
  set_int(s.socket, ZMQ_HEARTBEAT_TIMEOUT, static_cast<int>(options_.heartbeat_timeout.count()));
  set_int(s.socket, ZMQ_HEARTBEAT_TTL, static_cast<int>(options_.heartbeat_timeout.count()));
  const std::int64_t max_bytes = options_.max_message_bytes;
  zmq_setsockopt(s.socket, ZMQ_MAXMSGSIZE, &max_bytes, sizeof max_bytes);
  if (options_.curve) {
    const std::string secret = read_key_file(options_.curve->secret_key_file, "secret key");
    const std::string partner =
        read_key_file(options_.curve->partner_public_key_file, "partner public key");
    char public_key[41];
    zmq_curve_public(public_key, secret.c_str());
    if (options_.role == ChannelRole::bind) {
      set_int(s.socket, ZMQ_CURVE_SERVER, 1);
      zmq_setsockopt(s.socket, ZMQ_CURVE_SECRETKEY, secret.c_str(), 40);
      s.allowed_client_key = partner;
      void* zap = zmq_socket(s.context, ZMQ_REP);
      set_int(zap, ZMQ_LINGER, 0);
      if (zmq_bind(zap, "inproc://zeromq.zap.01") != 0)
        throw InternalError(std::string("cannot start the CURVE authenticator: ") +
                            zmq_strerror(zmq_errno()));
      s.zap_thread = std::thread([&s, zap] { s.run_zap(zap); });
      zmq_setsockopt(s.socket, ZMQ_ZAP_DOMAIN, "cosim", 5);
    } else {
      zmq_setsockopt(s.socket, ZMQ_CURVE_SERVERKEY, partner.c_str(), 40);
      zmq_setsockopt(s.socket, ZMQ_CURVE_PUBLICKEY, public_key, 40);
      zmq_setsockopt(s.socket, ZMQ_CURVE_SECRETKEY, secret.c_str(), 40);
    }
  }
  const std::string monitor_endpoint =
      "inproc://cosim-monitor-" + std::to_string(monitor_counter.fetch_add(1));
  zmq_socket_monitor(s.socket, monitor_endpoint.c_str(),
                     ZMQ_EVENT_CONNECTED | ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED |
                         ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_FAILED_AUTH |
                         ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                         ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL);
  s.monitor = zmq_socket(s.context, ZMQ_PAIR);
  set_int(s.monitor, ZMQ_LINGER, 0);
  zmq_connect(s.monitor, monitor_endpoint.c_str());
  const ParsedEndpoint& parsed = s.endpoint;
  s.endpoint_text = options_.endpoint;
  bool ipv6 = false;
  const std::string address = zmq_address(options_.endpoint, parsed, ipv6);
  if (ipv6) set_int(s.socket, ZMQ_IPV6, 1);
  if (parsed.ipc && options_.role == ChannelRole::connect) {
    // Checked before ZeroMQ connects: now when the file is there, else at the first send or
    // receive, once it appears (within that call's deadline).
    s.address = address;
    s.connect_pending = true;
    s.connect_if_present();
    return;
  }
  if (parsed.ipc) ipc::prepare_bind(options_.endpoint, parsed.path);
  // An ipc socket file is created owner-only (0600): ZeroMQ binds in this thread, so the umask
  // covers the file and no partner ever sees it with a looser mode.
  const mode_t mask = parsed.ipc ? ::umask(0177) : 0;
  const int rc = options_.role == ChannelRole::bind ? zmq_bind(s.socket, address.c_str())
                                                    : zmq_connect(s.socket, address.c_str());
  if (parsed.ipc) ::umask(mask);
  if (rc != 0) {
    const std::string why = zmq_strerror(zmq_errno());
    const bool in_use = zmq_errno() == EADDRINUSE;
    state_.reset();  // closes what was opened
    const std::string text = std::string("cannot ") +
                             (options_.role == ChannelRole::bind ? "bind" : "connect") +
                             " the coupling endpoint '" + options_.endpoint + "': " + why;
    if (in_use) throw PartnerError(text + " (another run uses it?)");
    throw InputError(text);
  }
  // The socket file is the owner's only, whatever the umask: another user cannot connect.
  if (parsed.ipc) ::chmod(parsed.path.c_str(), 0600);
}

Channel::~Channel() = default;

bool Channel::partner_connected() const noexcept {
  if (state_->connect_pending) return false;
  state_->drain_monitor();
  return state_->partner_fd >= 0 && !state_->partner_lost;
}

void Channel::send(std::span<const std::byte> bytes) {
  auto& s = *state_;
  const auto start = Clock::now();
  s.drain_monitor();
  if (s.partner_lost)
    throw PartnerGone(
        "the connection to the partner was lost before sending (the partner ended "
        "or stopped answering ZeroMQ heartbeats)");
  const milliseconds deadline =
      s.partner_fd >= 0 ? options_.receive_deadline : options_.connect_deadline;
  if (s.connect_pending) s.wait_for_socket_file(start + deadline, deadline);
  const auto spent = std::chrono::duration_cast<milliseconds>(Clock::now() - start);
  set_int(s.socket, ZMQ_SNDTIMEO,
          static_cast<int>(std::max<long long>(1, (deadline - spent).count())));
  if (zmq_send(s.socket, bytes.data(), bytes.size(), 0) < 0) {
    if (zmq_errno() == EAGAIN) {
      s.drain_monitor();
      if (s.partner_fd < 0)
        throw PartnerTimeout("a partner to connect to " + options_.endpoint, deadline,
                             "the partner never connected");
      throw PartnerTimeout("room in the send queue", deadline, "the partner does not read");
    }
    throw PartnerGone(std::string("sending to the partner failed: ") + zmq_strerror(zmq_errno()));
  }
}

bool Channel::try_send(std::span<const std::byte> bytes, milliseconds deadline) noexcept {
  auto& s = *state_;
  if (s.connect_pending) return false;
  s.drain_monitor();
  if (s.partner_lost || s.partner_fd < 0) return false;
  const int timeout = static_cast<int>(deadline.count());
  zmq_setsockopt(s.socket, ZMQ_SNDTIMEO, &timeout, sizeof timeout);
  return zmq_send(s.socket, bytes.data(), bytes.size(), 0) >= 0;
}

std::span<const std::byte> Channel::receive(milliseconds deadline, const std::string& waiting_for) {
  auto& s = *state_;
  if (s.message_open) zmq_msg_close(&s.message);
  s.message_open = false;
  // Takes one waiting message, in aligned memory (copied when ZeroMQ's buffer is not aligned).
  auto take = [&s](std::span<const std::byte>& view) {
    zmq_msg_init(&s.message);
    if (zmq_msg_recv(&s.message, s.socket, ZMQ_DONTWAIT) < 0) {
      const int error = zmq_errno();
      zmq_msg_close(&s.message);
      if (error != EAGAIN)
        throw PartnerGone(std::string("receiving from the partner failed: ") + zmq_strerror(error));
      return false;
    }
    s.message_open = true;
    const auto* data = static_cast<const std::byte*>(zmq_msg_data(&s.message));
    const std::size_t size = zmq_msg_size(&s.message);
    if (reinterpret_cast<std::uintptr_t>(data) % 8 == 0) {
      view = {data, size};
    } else {
      s.aligned.resize((size + 7) / 8);
      if (size != 0) std::memcpy(s.aligned.data(), data, size);
      view = {reinterpret_cast<const std::byte*>(s.aligned.data()), size};
    }
    return true;
  };
  const auto end = Clock::now() + deadline;
  std::span<const std::byte> view;
  for (;;) {
    const bool connected = s.connect_if_present();  // a pending ipc side: once its file is there
    if (connected && take(view)) return view;
    throw_if_stop_requested(("while waiting for " + waiting_for).c_str());
    s.drain_monitor();
    if (!s.handshake_failure.empty()) {
      // A connecting side was refused by the partner: no use waiting. A binding side keeps
      // waiting for the rightful partner (a stranger must not end the run) and says so.
      if (options_.role == ChannelRole::connect)
        throw PartnerError("the partner on " + options_.endpoint +
                           " refused the connection: " + s.handshake_failure);
      if (!s.handshake_failure_logged)
        spdlog::warn("a connection attempt on {} failed: {}", options_.endpoint,
                     s.handshake_failure);
      s.handshake_failure_logged = true;
    }
    if (s.partner_lost) {
      // A message that arrived just before the connection closed is still delivered first.
      if (take(view)) return view;
      throw PartnerGone("the connection to the partner was lost while waiting for " + waiting_for +
                        " (the partner process ended, or stopped answering ZeroMQ heartbeats for " +
                        std::to_string(options_.heartbeat_timeout.count()) +
                        " ms, or sent a message over max_message_bytes = " +
                        std::to_string(options_.max_message_bytes) +
                        " B, on which ZeroMQ closes the connection)");
    }
    const auto now = Clock::now();
    if (now >= end) {
      if (s.partner_fd < 0)
        throw PartnerTimeout(waiting_for, deadline,
                             "the partner never connected to " + options_.endpoint +
                                 (s.handshake_failure.empty()
                                      ? std::string()
                                      : "; a connection attempt failed: " + s.handshake_failure));
      throw PartnerTimeout(waiting_for, deadline, "the partner is connected but stopped answering");
    }
    const auto left = std::chrono::duration_cast<milliseconds>(end - now).count() + 1;
    zmq_pollitem_t items[] = {{s.socket, 0, ZMQ_POLLIN, 0}, {s.monitor, 0, ZMQ_POLLIN, 0}};
    zmq_poll(items, 2, static_cast<long>(std::min<long long>(left, connected ? 1000 : 10)));
  }
}

void Channel::drain_until_partner_leaves(milliseconds limit) noexcept {
  auto& s = *state_;
  const auto end = Clock::now() + limit;
  for (;;) {
    zmq_msg_t dropped;
    zmq_msg_init(&dropped);
    while (zmq_msg_recv(&dropped, s.socket, ZMQ_DONTWAIT) >= 0) {
    }
    zmq_msg_close(&dropped);
    s.drain_monitor();
    const auto now = Clock::now();
    if (s.partner_lost || s.partner_fd < 0 || now >= end) return;
    zmq_pollitem_t items[] = {{s.socket, 0, ZMQ_POLLIN, 0}, {s.monitor, 0, ZMQ_POLLIN, 0}};
    zmq_poll(items, 2,
             static_cast<long>(std::chrono::duration_cast<milliseconds>(end - now).count() + 1));
  }
}

void Channel::flush_on_close(milliseconds linger) {
  set_int(state_->socket, ZMQ_LINGER, static_cast<int>(linger.count()));
}

}  // namespace cosim::coupling
