// --print-keys FORMAT for the programs that read scenes: the keys they read (markdown or json),
// or "all", the whole reference (docs/scene_keys.md); printed before any required option counts.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "cosim/coupling/scene_registry.hpp"

namespace cosim::keys {

inline void add_print_keys_option(CLI::App& app, const std::string& program) {
  app.add_option_function<std::string>(
      "--print-keys",
      [program](const std::string& format) {
        print_keys_of(program, format);
        throw CLI::Success();
      },
      "print the scene keys this program reads and exit: markdown or json (their unit, range, "
      "default, meaning), or all (every program's, as docs/scene_keys.md)");
}

}  // namespace cosim::keys
