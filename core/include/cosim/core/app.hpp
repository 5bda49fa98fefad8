// The common frame of every executable: logging set-up and the mapping of errors to exit codes.
#pragma once

#include <functional>
#include <string>

namespace cosim {

// Sets the default logger: "[program] level: message" to stderr. level: trace..off.
void setup_logging(const std::string& program, const std::string& level = "info");

// Runs `body` and returns its exit code; a cosim::Error ends with its own code and a one-line
// "program: error: ..." message, any other exception with code 1 (internal error).
int run_guarded(const std::string& program, const std::function<int()>& body);

}  // namespace cosim
