// Reading an input file safely (input_file.hpp).
#include "cosim/core/input_file.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim {

std::size_t check_input_file(const std::string& path, std::size_t max_bytes,
                             const std::string& what) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0)
    throw InputError(path + ": cannot open the " + what + ": " + std::strerror(errno));
  if (!S_ISREG(info.st_mode))
    throw InputError(path + ": the " + what + " is not a regular file" +
                     (S_ISDIR(info.st_mode) ? " (a folder)" : ""));
  if (std::size_t(info.st_size) > max_bytes)
    throw InputError(path + ": the " + what + " is " + count_text(double(info.st_size)) +
                     " bytes, more than the " + count_text(double(max_bytes)) + " allowed");
  return std::size_t(info.st_size);
}

std::string read_input_file(const std::string& path, std::size_t max_bytes,
                            const std::string& what) {
  check_input_file(path, max_bytes, what);
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw InputError(path + ": cannot open the " + what);
  std::stringstream text;
  text << stream.rdbuf();
  if (text.str().size() > max_bytes)  // grew since the check
    throw InputError(path + ": the " + what + " is more than " + count_text(double(max_bytes)) +
                     " bytes");
  return text.str();
}

}  // namespace cosim
