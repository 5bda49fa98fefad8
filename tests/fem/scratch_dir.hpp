// Test helper: one scratch folder per test process under the system's temporary folder,
// created on first use and removed when the process ends.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace cosim::fem::testing {

inline std::filesystem::path scratch_dir(const std::string& prefix) {
  struct Holder {
    std::filesystem::path path;
    ~Holder() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static Holder holder{std::filesystem::temp_directory_path() /
                       (prefix + "_" + std::to_string(::getpid()))};
  std::filesystem::create_directories(holder.path);
  return holder.path;
}

}  // namespace cosim::fem::testing
