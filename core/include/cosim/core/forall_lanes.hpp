// forall with a group of GPU threads ("lanes") per index, for loops whose body has an inner loop
// (the neighbours of a particle) that the lanes share, with a sum across the group; on the CPU a
// group is one thread and the sum is the identity, so one source serves both.
//
//   cosim::forall_lanes(backend, n, lanes, [=] COSIM_LAMBDA (std::size_t i, cosim::Lanes g) {
//     double s = 0;
//     for (k = begin[i] + g.rank; k < begin[i + 1]; k += g.size) s += a[k];
//     s = g.sum(s);                  // every lane of the group gets the total
//     if (g.leader()) out[i] = s;
//   });
//
// lanes is a power of two, 1 ... 32; the lanes of a group sit in one warp. Every lane of a group
// must call sum() the same number of times (the group synchronises there).
#pragma once

#include <cstddef>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/host_device.hpp"

namespace cosim {

// The lanes working on one index.
struct Lanes {
  unsigned rank = 0;  // this lane's place in the group, 0 ... size - 1
  unsigned size = 1;  // lanes per index (1 on the CPU)
  unsigned mask = 1;  // the group's lanes in the warp (GPU only)

  COSIM_HD bool leader() const { return rank == 0; }
  // The group's first `width` lanes as a group of their own (width a power of two, at most
  // size; on the CPU the group itself): only the lanes with rank < width may use it, and they
  // sum as a group of `width` lanes launched with that many per index would, to the bit.
  COSIM_HD Lanes first(unsigned width) const {
    Lanes part = *this;
#if defined(__CUDA_ARCH__)
    part.size = width;
    part.mask = (width == 32 ? 0xffffffffu : ((1u << width) - 1u)) << (__ffs(mask) - 1);
#else
    (void)width;
#endif
    return part;
  }

  // The sum of v over the group, the same on every lane (an xor butterfly: lane a computes
  // x_a + x_b where lane b computes x_b + x_a, so the totals agree bitwise).
  template <class T>
  COSIM_HD T sum(T v) const {
#if defined(__CUDA_ARCH__)
    for (unsigned offset = size / 2; offset > 0; offset /= 2)
      v += __shfl_xor_sync(mask, v, offset, size);
#endif
    return v;
  }
  // The leader's v, on every lane of the group (every lane must call it).
  template <class T>
  COSIM_HD T from_leader(T v) const {
#if defined(__CUDA_ARCH__)
    v = __shfl_sync(mask, v, 0, size);
#endif
    return v;
  }
};

#if defined(__CUDACC__)
namespace detail {
template <unsigned MinBlocks, class Body>
__global__ void __launch_bounds__(forall_block_size, MinBlocks)
    forall_lanes_kernel(std::size_t n, unsigned lanes, Body body) {
  const std::size_t thread = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x;
  const std::size_t stride = std::size_t(blockDim.x) * gridDim.x / lanes;
  Lanes group;
  group.size = lanes;
  group.rank = threadIdx.x & (lanes - 1);
  const unsigned first = (threadIdx.x & 31u) & ~(lanes - 1);
  group.mask = (lanes == 32 ? 0xffffffffu : ((1u << lanes) - 1u)) << first;
  // Grid-stride over indices; all lanes of a group share i, so they leave the loop together.
  for (std::size_t i = thread / lanes; i < n; i += stride) body(i, group);
}
}  // namespace detail
#endif

// Whether a group of `lanes` threads per index can be formed: a power of two from 1 to 32.
constexpr bool is_lane_count(unsigned lanes) {
  return lanes >= 1 && lanes <= 32 && (lanes & (lanes - 1)) == 0;
}

// MinBlocks: blocks of 256 threads that must fit on one SM at once (the compiler caps the
// registers per thread to allow it: 1 leaves it free, 3 gives at most 80, 4 at most 64).
// serial_below: below this many indices the CPU loop runs on the calling thread (forall's
// threshold by default; a loop whose index walks a neighbour list, about a microsecond of work,
// passes a lower one).
template <unsigned MinBlocks = 1, class Body>
void forall_lanes(const Backend& backend, std::size_t n, unsigned lanes, Body body,
                  std::size_t serial_below = forall_serial_below) {
  if (!is_lane_count(lanes))
    throw InternalError("forall_lanes: lanes must be a power of two from 1 to 32");
  if (n == 0) return;
  if (backend.is_cuda()) {
#if defined(__CUDACC__)
    const std::size_t blocks_needed = (n * lanes + forall_block_size - 1) / forall_block_size;
    const unsigned blocks = blocks_needed > 65535u * 32u ? 65535u * 32u : unsigned(blocks_needed);
    detail::forall_lanes_kernel<MinBlocks>
        <<<blocks, forall_block_size, 0, static_cast<cudaStream_t>(backend.stream())>>>(n, lanes,
                                                                                        body);
    COSIM_CUDA_CHECK_LAUNCH();
    return;
#else
    throw InternalError(
        "cosim::forall_lanes called with the CUDA backend from a source compiled without nvcc: "
        "list the file in cosim_kernel_sources() in its CMakeLists.txt");
#endif
  }
#pragma omp parallel for schedule(static) if (n >= serial_below)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i)
    body(static_cast<std::size_t>(i), Lanes{});
}

}  // namespace cosim
