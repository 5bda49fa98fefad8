// The transport under the coupling protocol: one ZeroMQ PAIR socket over ipc:// or tcp://, with a
// deadline on every receive, ZeroMQ heartbeats, LINGER 0, a socket monitor that notices a lost
// partner at once, and the security rules (loopback unless the scene names an address, CURVE
// off-machine, no wildcard listening without CURVE). Messages are whole byte buffers.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

namespace cosim {
class SceneSection;
}

namespace cosim::coupling {

enum class ChannelRole { bind, connect };

// ZeroMQ CURVE key files (Z85 text, 40 characters; written by the `coupling_keygen` tool).
struct CurveKeys {
  std::string secret_key_file;          // our secret key (the public key is derived from it)
  std::string partner_public_key_file;  // the partner's public key: required when connecting
                                        // (the server's); when binding, only that client is let in
};

struct ChannelOptions {
  std::string endpoint;  // "ipc:///tmp/cosim.sock" or "tcp://127.0.0.1:5555"
  ChannelRole role = ChannelRole::bind;
  // Time allowed for the partner to appear and complete the handshake.
  std::chrono::milliseconds connect_deadline{10000};
  // Time allowed for every later receive (must exceed the partner's compute time per window).
  std::chrono::milliseconds receive_deadline{5000};
  // True when the scene gave receive_deadline; else the solvers set window_receive_deadline.
  bool receive_deadline_from_scene = false;
  // ZeroMQ heartbeats (ZMQ_HEARTBEAT_IVL / _TIMEOUT): a silent connection is dropped.
  std::chrono::milliseconds heartbeat_interval{500};
  std::chrono::milliseconds heartbeat_timeout{2000};
  // Largest message accepted [bytes] (ZMQ_MAXMSGSIZE): bounds the memory a partner can make us use.
  std::int64_t max_message_bytes = 256 << 20;
  // True when the scene file itself named the endpoint's address: only then may a tcp endpoint
  // leave loopback (and then CURVE is required).
  bool address_named_by_scene = false;
  std::optional<CurveKeys> curve;
};

// Reads [coupling.channel] of a scene: endpoint, connect_deadline [s], receive_deadline [s],
// heartbeat_interval [s], heartbeat_timeout [s], max_message_bytes, curve_secret_key_file,
// curve_partner_public_key_file. The role is not in the scene (both sides read the same scene);
// it is given by the caller.
ChannelOptions channel_options_from_scene(const SceneSection& channel, ChannelRole role);

// The receive deadline of a scene that names none: 5 s, or 20 ms for each SPH step and each FEM
// step of a window when that is longer (the partner's work between two messages, with room for a
// slow machine; a partner that died is noticed sooner, by the ZeroMQ heartbeats).
std::chrono::milliseconds window_receive_deadline(double sph_steps_per_window,
                                                  double fem_steps_per_window);

// Throws cosim::InputError (exit 2) when the endpoint is malformed or breaks the security rules.
void check_endpoint_security(const ChannelOptions& options);

// One connection to one partner. Not thread-safe; one per process side.
class Channel {
 public:
  // Binds or connects; throws InputError/PartnerError. An ipc socket file is checked first
  // (ipc_socket_file.hpp); a connecting side whose file is not there yet checks and connects it
  // in the first send or receive, within that call's deadline (InputError when refused).
  explicit Channel(ChannelOptions options);
  ~Channel();  // closes (LINGER 0), removes a stale ipc socket file of this user's
  Channel(const Channel&) = delete;
  Channel& operator=(const Channel&) = delete;

  // Sends one message (one ZeroMQ frame). Throws PartnerGone when the connection is lost.
  void send(std::span<const std::byte> bytes);
  // Best effort within `deadline` (used for abort messages); false when it could not be queued.
  bool try_send(std::span<const std::byte> bytes, std::chrono::milliseconds deadline) noexcept;
  // Waits up to `deadline` for one message; the returned view is 8-byte aligned (copied into an
  // aligned buffer when ZeroMQ's was not) and valid until the next receive. Throws PartnerTimeout
  // (naming `waiting_for`) or PartnerGone.
  std::span<const std::byte> receive(std::chrono::milliseconds deadline,
                                     const std::string& waiting_for);
  // Lets the last sent messages leave (bounded linger) before the socket is closed. Only for a
  // last message after which the partner sends nothing (the finish acknowledgement).
  void flush_on_close(std::chrono::milliseconds linger);
  // After a last message that the partner may cross with its own (an abort): keeps reading and
  // dropping what comes until the partner disconnects or `limit` passes. (libzmq 4.3.4 can
  // abort() on a connection that closes while a lingering socket refuses its input.)
  void drain_until_partner_leaves(std::chrono::milliseconds limit) noexcept;

  const ChannelOptions& options() const noexcept { return options_; }
  bool partner_connected() const noexcept;

  struct State;  // (public only so that the implementation's helpers can name it)

 private:
  ChannelOptions options_;
  std::unique_ptr<State> state_;
};

}  // namespace cosim::coupling
