// Error checking for every CUDA runtime call and kernel launch, with file and line.
#pragma once

#include "cosim/core/errors.hpp"

#if defined(COSIM_HAVE_CUDA)
#include <cuda_runtime_api.h>

#include <string>

namespace cosim::detail {
[[noreturn]] void throw_cuda_error(cudaError_t status, const char* expression, const char* file,
                                   int line);
}  // namespace cosim::detail

// COSIM_CUDA_CHECK(cudaMalloc(...)): throws cosim::InternalError naming the call, file and line.
#define COSIM_CUDA_CHECK(expression)                                                          \
  do {                                                                                        \
    const cudaError_t cosim_cuda_status_ = (expression);                                      \
    if (cosim_cuda_status_ != cudaSuccess)                                                    \
      ::cosim::detail::throw_cuda_error(cosim_cuda_status_, #expression, __FILE__, __LINE__); \
  } while (0)

// After a <<<...>>> launch: reports launch-configuration errors at the launch site.
#define COSIM_CUDA_CHECK_LAUNCH() COSIM_CUDA_CHECK(cudaGetLastError())
#endif
