// Test helper: where the project's executables and source files are, also when the test binaries
// were moved (device-bundle puts every executable into one bin/ folder on the GPU machine).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace cosim::testing {

// The executable of the same file name beside this test binary when there is one, else the
// path the build compiled in.
inline std::string sibling_executable(const std::string& compiled_path) {
  std::error_code error;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    const auto beside = self.parent_path() / std::filesystem::path(compiled_path).filename();
    if (std::filesystem::exists(beside, error)) return beside.string();
  }
  return compiled_path;
}

// The source tree: $COSIM_SOURCE_DIR when set (on the GPU machine: the repository root there),
// else the path the build compiled in.
inline std::string source_dir(const std::string& compiled_path) {
  if (const char* from_environment = std::getenv("COSIM_SOURCE_DIR"); from_environment && *from_environment)
    return from_environment;
  return compiled_path;
}

}  // namespace cosim::testing
