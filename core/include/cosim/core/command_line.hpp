// The command-line frame every executable shares: CLI11 parse errors as bad input (exit 2),
// --help as success, and the scene loaded with its --set overrides applied.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"

namespace cosim {

// Parses argv; returns an exit code when the program should stop now (--help: 0), nothing when
// it should go on. A bad command line throws InputError (exit code 2) naming the problem.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::ParseError& error) {
    throw InputError(std::string("command line: ") + error.what() + " (see --help)");
  }
  return std::nullopt;
}

// Reads a scene file and applies "dotted.key=value" overrides in order, before any key is read.
inline Scene load_scene(const std::string& file, const std::vector<std::string>& overrides) {
  Scene scene = Scene::from_file(file);
  for (const auto& assignment : overrides) scene.apply_override(assignment);
  return scene;
}

}  // namespace cosim
