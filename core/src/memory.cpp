// Allocation and checked copies of raw memory on the CPU and CUDA backends.
#include "cosim/core/memory.hpp"

#include <cstdlib>
#include <cstring>
#include <new>
#include <string>

#include "cosim/core/cuda_check.hpp"
#include "cosim/core/errors.hpp"

namespace cosim {

MemorySpace memory_space(const Backend& backend) noexcept {
  return backend.is_cuda() ? MemorySpace::device : MemorySpace::host;
}

void* allocate_bytes(const Backend& backend, std::size_t bytes) {
  if (bytes == 0) return nullptr;
  if (backend.is_cuda()) {
#if defined(COSIM_HAVE_CUDA)
    void* pointer = nullptr;
    COSIM_CUDA_CHECK(cudaSetDevice(backend.device()));
    COSIM_CUDA_CHECK(cudaMalloc(&pointer, bytes));
    return pointer;
#endif
  }
  constexpr std::size_t alignment = 64;
  const std::size_t rounded = (bytes + alignment - 1) / alignment * alignment;
  void* pointer = std::aligned_alloc(alignment, rounded);
  if (!pointer) throw InternalError("host allocation of " + std::to_string(bytes) + " bytes failed");
  return pointer;
}

void free_bytes(const Backend& backend, void* pointer) noexcept {
  if (!pointer) return;
  if (backend.is_cuda()) {
#if defined(COSIM_HAVE_CUDA)
    cudaFree(pointer);
    return;
#endif
  }
  std::free(pointer);
}

void copy_bytes(void* destination, MemorySpace destination_space, const void* source,
                MemorySpace source_space, std::size_t bytes, const Backend& backend) {
  if (bytes == 0) return;
  if (!destination || !source) throw InternalError("copy_bytes: null pointer for a non-empty copy");
  if (destination_space == MemorySpace::host && source_space == MemorySpace::host) {
    std::memcpy(destination, source, bytes);
    return;
  }
#if defined(COSIM_HAVE_CUDA)
  const cudaMemcpyKind kind =
      destination_space == MemorySpace::host
          ? cudaMemcpyDeviceToHost
          : (source_space == MemorySpace::host ? cudaMemcpyHostToDevice : cudaMemcpyDeviceToDevice);
  auto stream = static_cast<cudaStream_t>(backend.stream());
  COSIM_CUDA_CHECK(cudaMemcpyAsync(destination, source, bytes, kind, stream));
  COSIM_CUDA_CHECK(cudaStreamSynchronize(stream));
#else
  (void)backend;
  throw InternalError("copy_bytes: device memory in a build without CUDA");
#endif
}

void zero_bytes(void* destination, std::size_t bytes, const Backend& backend) {
  if (bytes == 0) return;
  if (backend.is_cuda()) {
#if defined(COSIM_HAVE_CUDA)
    COSIM_CUDA_CHECK(cudaMemsetAsync(destination, 0, bytes, static_cast<cudaStream_t>(backend.stream())));
    return;
#endif
  }
  std::memset(destination, 0, bytes);
}

}  // namespace cosim
