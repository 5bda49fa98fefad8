// Messages of the typed protocol errors: one line each, naming what was expected and what came.
#include "cosim/coupling/protocol_errors.hpp"

#include <string>

#include "cosim/core/units.hpp"
namespace cosim::coupling {
namespace {

std::string protocol_message(const std::string& field, const std::string& expected,
                             const std::string& received, const std::string& context) {
  std::string text =
      "protocol error in " + field + ": expected " + expected + ", received " + received;
  if (!context.empty()) text += " (" + context + ")";
  return text;
}

}  // namespace

ProtocolError::ProtocolError(std::string field, std::string expected, std::string received,
                             const std::string& context)
    : PartnerError(protocol_message(field, expected, received, context)),
      field_(std::move(field)),
      expected_(std::move(expected)),
      received_(std::move(received)) {}

PartnerTimeout::PartnerTimeout(const std::string& waiting_for, std::chrono::milliseconds deadline,
                               const std::string& detail)
    : PartnerError("partner timeout: waited " + with_unit(1e-3 * double(deadline.count()), "s") +
                   " (the deadline) for " + waiting_for + ": nothing came" +
                   (detail.empty() ? std::string() : "; " + detail)) {}

PartnerAborted::PartnerAborted(std::string reason)
    : PartnerError("the partner aborted: " + reason), reason_(std::move(reason)) {}

}  // namespace cosim::coupling
