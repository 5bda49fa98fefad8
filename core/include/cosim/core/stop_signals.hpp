// Stop requests by signal (SIGINT, SIGTERM, SIGHUP): the handlers only record the signal in an
// async-signal-safe flag; the long loops check it and throw StopRequested, so the run ends by
// its normal failure path (Abort to the partner, outputs, summary.json, exit 128 + signal).
#pragma once

#include <exception>
#include <optional>
#include <string>

#include "cosim/core/errors.hpp"

namespace cosim {

// A run stopped by a signal: exit code 128 + the signal's number, the shell's convention.
class StopRequested : public Error {
 public:
  StopRequested(int signal, const std::string& where);
  int signal() const noexcept { return signal_; }

 private:
  int signal_;
};

// Installs the handlers of SIGINT, SIGTERM and SIGHUP. The first signal is recorded; a second
// one (of any of the three) ends the process at once by that signal's default action, for a
// run stuck where no loop checks the flag.
void install_stop_handlers();

// The signal that asked this process to stop, or 0.
int stop_signal() noexcept;

// Throws StopRequested when a stop signal has come; `where` names what it interrupted.
inline void throw_if_stop_requested(const char* where) {
  if (const int signal = stop_signal()) throw StopRequested(signal, where);
}

// When a stop signal has come and `error` is not the StopRequested itself: the StopRequested the
// run ends with instead (what fails after a stop, the partner gone or a wait cut short, is its
// consequence), its message naming `error`. Else nothing.
std::optional<StopRequested> stop_behind(const std::exception& error);

// "SIGTERM" for 15, ...; "signal N" for one without a name here.
std::string signal_name(int signal);

}  // namespace cosim
