// The run's output folder: made (with its parents) before anything is computed, or an InputError
// (exit 2) naming it and why; the same for every program.
#pragma once

#include <string>

namespace cosim::io {

// Makes `out_dir` and returns it; InputError when it cannot be made or is not a folder.
std::string make_output_folder(const std::string& out_dir);

}  // namespace cosim::io
