// Host-compiled logging for the nvcc-compiled solver sources (see log.hpp).
#include "log.hpp"

#include <spdlog/spdlog.h>

namespace cosim::sph {

void log_info(const std::string& message) { spdlog::info("{}", message); }

}  // namespace cosim::sph
