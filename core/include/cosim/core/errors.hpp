// Typed errors and the exit codes every executable of the project uses (documented in README).
#pragma once

#include <stdexcept>
#include <string>

namespace cosim {

// Exit codes, the same for every executable.
enum class ExitCode : int {
  success = 0,
  internal_error = 1,    // a bug or an unexpected system failure
  bad_input = 2,         // command line, scene, mesh
  partner_failure = 3,   // version mismatch, timeout, partner gone, malformed message
  numerical_failure = 4  // NaN, instability
};

// Base of all project errors: carries the exit code the executable should end with.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  ExitCode code() const noexcept { return code_; }
  int exit_code() const noexcept { return static_cast<int>(code_); }

 private:
  ExitCode code_;
};

struct InternalError : Error {
  explicit InternalError(const std::string& what) : Error(ExitCode::internal_error, what) {}
};
struct InputError : Error {
  explicit InputError(const std::string& what) : Error(ExitCode::bad_input, what) {}
};
struct PartnerError : Error {
  explicit PartnerError(const std::string& what) : Error(ExitCode::partner_failure, what) {}
};
struct NumericalError : Error {
  explicit NumericalError(const std::string& what) : Error(ExitCode::numerical_failure, what) {}
};

}  // namespace cosim
