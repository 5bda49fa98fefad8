// The typed failures of the coupling protocol: all are cosim::PartnerError (exit code 3) and say
// what was expected and what came, so a log line alone tells what went wrong between the solvers.
#pragma once

#include <chrono>
#include <string>

#include "cosim/core/errors.hpp"

namespace cosim::coupling {

// A message that breaks the contract: malformed buffer, wrong kind, wrong window index, wrong
// array length, non-finite value, or a handshake field that differs from ours. `field` names the
// message field ("hello.scene_hash", "window.contact_matrix_aa[17]"), `expected` and `received` the
// values (as text).
class ProtocolError : public PartnerError {
 public:
  ProtocolError(std::string field, std::string expected, std::string received,
                const std::string& context = {});
  const std::string& field() const noexcept { return field_; }
  const std::string& expected() const noexcept { return expected_; }
  const std::string& received() const noexcept { return received_; }

 private:
  std::string field_, expected_, received_;
};

// No message within the deadline (the partner never connected, or stopped answering).
class PartnerTimeout : public PartnerError {
 public:
  PartnerTimeout(const std::string& waiting_for, std::chrono::milliseconds deadline,
                 const std::string& detail = {});
};

// The connection to the partner was lost (the partner process died, or ZeroMQ heartbeats
// stopped coming back).
class PartnerGone : public PartnerError {
 public:
  explicit PartnerGone(const std::string& what) : PartnerError(what) {}
};

// The partner sent an abort control message with a reason.
class PartnerAborted : public PartnerError {
 public:
  explicit PartnerAborted(std::string reason);
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string reason_;
};

}  // namespace cosim::coupling
