// The run's output folder (output_folder.hpp).
#include "cosim/io/output_folder.hpp"

#include <filesystem>
#include <system_error>

#include "cosim/core/errors.hpp"

namespace cosim::io {

std::string make_output_folder(const std::string& out_dir) {
  std::error_code error;
  std::filesystem::create_directories(out_dir, error);
  if (error)
    throw InputError("--out " + out_dir + ": cannot make the output folder: " + error.message());
  if (!std::filesystem::is_directory(out_dir, error))
    throw InputError("--out " + out_dir + ": not a folder");
  return out_dir;
}

}  // namespace cosim::io
