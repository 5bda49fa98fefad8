// The stop-signal handlers and their flag (stop_signals.hpp).
#include "cosim/core/stop_signals.hpp"

#include <csignal>

namespace cosim {

namespace {

volatile std::sig_atomic_t received = 0;

extern "C" void on_stop_signal(int signal) {
  if (received != 0) {  // a second request: the default action (async-signal-safe calls only)
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  received = signal;
}

}  // namespace

StopRequested::StopRequested(int signal, const std::string& where)
    : Error(static_cast<ExitCode>(128 + signal), "stopped by " + signal_name(signal) +
                                                     " (exit code " + std::to_string(128 + signal) +
                                                     ") " + where),
      signal_(signal) {}

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking wait returns early and checks the flag
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) sigaction(signal, &action, nullptr);
}

int stop_signal() noexcept { return received; }

std::optional<StopRequested> stop_behind(const std::exception& error) {
  if (received == 0 || dynamic_cast<const StopRequested*>(&error)) return std::nullopt;
  return StopRequested(received, std::string("(then: ") + error.what() + ")");
}

std::string signal_name(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    case SIGKILL:
      return "SIGKILL";
  }
  return "signal " + std::to_string(signal);
}

}  // namespace cosim
