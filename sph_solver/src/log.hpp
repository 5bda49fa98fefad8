// Logging for sources that nvcc compiles: spdlog/fmt headers do not compile under nvcc 13, so
// those files hand finished messages to this host-compiled function.
#pragma once

#include <string>

namespace cosim::sph {

void log_info(const std::string& message);

}  // namespace cosim::sph
