// Reading an input file (a scene, a key, a mesh) safely: a regular file (not a FIFO, a device or
// a folder, which would block or never end), of at most a stated size, or a clear InputError.
#pragma once

#include <cstddef>
#include <string>

namespace cosim {

// Throws InputError naming `what` and the path unless `path` is a regular file of at most
// max_bytes bytes; returns its size [bytes].
std::size_t check_input_file(const std::string& path, std::size_t max_bytes,
                             const std::string& what);

// The whole text of a file that check_input_file accepts.
std::string read_input_file(const std::string& path, std::size_t max_bytes,
                            const std::string& what);

}  // namespace cosim
