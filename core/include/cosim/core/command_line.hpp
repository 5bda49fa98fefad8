// The command-line frame every executable shares: CLI11 parse errors as bad input (exit 2),
// --help as success, --device/--list-devices, and the scene loaded with its --set overrides.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"

namespace cosim {

// Parses argv; returns an exit code when the program should stop now (--help: 0), nothing when
// it should go on. A bad command line throws InputError (exit code 2) naming the problem.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& stop) {  // --help, --list-devices
    return app.exit(stop);
  } catch (const CLI::ParseError& error) {
    throw InputError(std::string("command line: ") + error.what() + " (see --help)");
  }
  return std::nullopt;
}

// --device N: the CUDA device among the visible ones (CUDA_VISIBLE_DEVICES applies, as in CUDA);
// ignored, with a log line, when the backend is the CPU. --list-devices: prints the visible
// devices and exits 0 (before any required option is checked).
inline void add_device_options(CLI::App& app, int& device) {
  app.add_option("--device", device,
                 "CUDA device number among the visible ones (default 0; ignored on the CPU)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            const bool digits = !text.empty() && text.size() <= 4 &&
                                text.find_first_not_of("0123456789") == std::string::npos;
            return digits ? std::string()
                          : "expected a device number 0, 1, ... (as --list-devices shows), got '" +
                                text + "'";
          },
          "N"));
  app.add_flag_callback(
      "--list-devices",
      [] {
        std::fputs(describe_cuda_devices().c_str(), stdout);
        throw CLI::Success();
      },
      "print the visible CUDA devices (number, name, PCI bus id) and exit");
}

// --progress-fd FD: the launcher's pipe for progress lines (progress_channel.hpp).
inline void add_progress_option(CLI::App& app, int& fd) {
  app.add_option("--progress-fd", fd,
                 "write `progress key=value ...` lines to this open file descriptor (the "
                 "launcher's pipe) as well as to the log")
      ->check(CLI::Range(0, 1 << 20));
}

// Reads a scene file and applies "dotted.key=value" overrides in order, before any key is read.
inline Scene load_scene(const std::string& file, const std::vector<std::string>& overrides) {
  Scene scene = Scene::from_file(file);
  for (const auto& assignment : overrides) scene.apply_override(assignment);
  return scene;
}

}  // namespace cosim
