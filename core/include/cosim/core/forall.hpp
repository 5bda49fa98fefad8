// The one-source loop dispatcher: a loop body written once as a host/device lambda runs on the
// CPU (OpenMP) or on CUDA, chosen by the Backend at run time (the pattern of MFEM's forall).
//
//   cosim::forall(backend, n, [=] COSIM_LAMBDA (std::size_t i) { y[i] += a * x[i]; });
//
// A source file that calls forall must be listed in cosim_kernel_sources() in CMake, so that nvcc
// compiles it when CUDA is on; without CUDA the same file compiles with g++ alone.
#pragma once

#include <cstddef>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/host_device.hpp"

#if defined(__CUDACC__)
#include <cuda_runtime.h>

#include "cosim/core/cuda_check.hpp"
#endif

namespace cosim {

inline constexpr unsigned forall_block_size = 256;
// Below this many iterations the CPU loop runs on the calling thread: an OpenMP region costs
// more than the loop, and far more on a loaded machine (spinning barriers).
inline constexpr std::size_t forall_serial_below = 4096;

#if defined(__CUDACC__)
namespace detail {
template <class Body>
__global__ void __launch_bounds__(forall_block_size) forall_kernel(std::size_t n, Body body) {
  // Grid-stride loop: every index is processed for any n, whatever the grid size.
  for (std::size_t i = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; i < n;
       i += std::size_t(blockDim.x) * gridDim.x)
    body(i);
}
}  // namespace detail
#endif

// Runs body(i) for i in [0, n). On CUDA the launch is asynchronous on backend.stream(); the
// launch itself is error-checked. On the CPU it returns when the loop is done.
template <class Body>
void forall(const Backend& backend, std::size_t n, Body body) {
  if (n == 0) return;
  if (backend.is_cuda()) {
#if defined(__CUDACC__)
    const std::size_t blocks_needed = (n + forall_block_size - 1) / forall_block_size;
    const unsigned blocks = blocks_needed > 65535u * 32u ? 65535u * 32u : unsigned(blocks_needed);
    detail::forall_kernel<<<blocks, forall_block_size, 0,
                            static_cast<cudaStream_t>(backend.stream())>>>(n, body);
    COSIM_CUDA_CHECK_LAUNCH();
    return;
#else
    throw InternalError(
        "cosim::forall called with the CUDA backend from a source compiled without nvcc: list "
        "the file in cosim_kernel_sources() in its CMakeLists.txt");
#endif
  }
#pragma omp parallel for schedule(static) if (n >= forall_serial_below)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i)
    body(static_cast<std::size_t>(i));
}

}  // namespace cosim
