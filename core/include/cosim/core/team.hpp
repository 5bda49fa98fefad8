// A cooperative team: one source for algorithms whose whole loop (an iterative solver, many time
// steps) runs in one launch. On CUDA the team is one thread block (up to 1,024 threads, dynamic
// shared memory, block reductions by warp shuffles); on the CPU it is the calling thread, whose
// loops run under OpenMP when long. The body is written once:
//
//   cosim::run_team(backend, threads, shared_bytes, [=] COSIM_LAMBDA (cosim::Team& team) {
//     team.for_each(n, [&](std::size_t i) { y[i] = a * x[i]; });      // index i: one thread
//     team.sync();                                                    // all writes visible
//     const auto dot = team.sum<1>(n, [&](std::size_t i) { return cosim::Sums<1>{{x[i] * y[i]}};
//     });
//   });
//
// Rules: every thread of the team must make the same calls in the same order (sum and sync are
// barriers); for_each gives index i to the same thread in every call (i = rank + k * size), so a
// thread may read what it wrote at its own indices without a sync, but must sync() before reading
// other indices; sum's totals are bitwise the same on every thread (so decisions taken on them
// are uniform). The summation order is fixed for a given team size (CPU: chunks of 1,024 in
// order, whatever the number of OpenMP threads).
#pragma once

#include <cstddef>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/host_device.hpp"

#if defined(__CUDACC__)
#include <cuda_runtime.h>

#include "cosim/core/cuda_check.hpp"
#endif

namespace cosim {

inline constexpr unsigned team_max_threads = 1024;
inline constexpr int team_max_sums = 8;  // values one sum() may reduce at once

// K partial sums reduced together (one barrier for all of them).
template <int K>
struct Sums {
  double value[K];
  COSIM_HD double& operator[](int k) { return value[k]; }
  COSIM_HD double operator[](int k) const { return value[k]; }
};

class Team {
 public:
  COSIM_HD Team(double* reduction_slots, void* shared) : slots_(reduction_slots), shared_(shared) {}

  COSIM_HD unsigned rank() const {
#if defined(__CUDA_ARCH__)
    return threadIdx.x;
#else
    return 0;
#endif
  }
  COSIM_HD unsigned size() const {
#if defined(__CUDA_ARCH__)
    return blockDim.x;
#else
    return 1;
#endif
  }
  COSIM_HD bool leader() const { return rank() == 0; }
  // The team's dynamic shared memory (the bytes asked of run_team); host memory on the CPU.
  COSIM_HD void* shared_memory() const { return shared_; }

  // f(i) for i in [0, n).
  template <class F>
  COSIM_HD void for_each(std::size_t n, F&& f) const {
#if defined(__CUDA_ARCH__)
    for (std::size_t i = threadIdx.x; i < n; i += blockDim.x) f(i);
#else
#pragma omp parallel for schedule(static) if (n >= forall_serial_below)
    for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i)
      f(static_cast<std::size_t>(i));
#endif
  }

  // All threads wait here; then every write before it is visible to the whole team.
  COSIM_HD void sync() const {
#if defined(__CUDA_ARCH__)
    __syncthreads();
#endif
  }

  // The sums over i in [0, n) of f(i) (a Sums<K>), on every thread alike. A barrier.
  template <int K, class F>
  COSIM_HD Sums<K> sum(std::size_t n, F&& f) {
    static_assert(K >= 1 && K <= team_max_sums, "Team::sum reduces 1 to team_max_sums values");
    Sums<K> total;
    for (int k = 0; k < K; ++k) total[k] = 0;
#if defined(__CUDA_ARCH__)
    for (std::size_t i = threadIdx.x; i < n; i += blockDim.x) {
      const Sums<K> v = f(i);
      for (int k = 0; k < K; ++k) total[k] += v[k];
    }
    // Butterfly in the warp (every lane gets the same bits), one slot per warp, then every warp
    // reduces the slots alike. Two slot buffers used alternately: the barrier of the next sum
    // separates this sum's reads from the writes of the one after.
    const unsigned lane = threadIdx.x & 31u, warp = threadIdx.x >> 5, warps = blockDim.x >> 5;
    for (int k = 0; k < K; ++k)
      for (unsigned offset = 16; offset > 0; offset /= 2)
        total[k] += __shfl_xor_sync(0xffffffffu, total[k], offset);
    double* slots = slots_ + parity_ * 32 * team_max_sums;
    parity_ ^= 1u;
    if (lane == 0)
      for (int k = 0; k < K; ++k) slots[warp * team_max_sums + k] = total[k];
    __syncthreads();
    for (int k = 0; k < K; ++k) {
      double v = lane < warps ? slots[lane * team_max_sums + k] : 0.0;
      for (unsigned offset = 16; offset > 0; offset /= 2)
        v += __shfl_xor_sync(0xffffffffu, v, offset);
      total[k] = v;
    }
#else
    constexpr std::size_t chunk = 1024;
    const std::size_t chunks = (n + chunk - 1) / chunk;
    auto chunk_sum = [&](std::size_t c) {
      Sums<K> s;
      for (int k = 0; k < K; ++k) s[k] = 0;
      const std::size_t end = (c + 1) * chunk < n ? (c + 1) * chunk : n;
      for (std::size_t i = c * chunk; i < end; ++i) {
        const Sums<K> v = f(i);
        for (int k = 0; k < K; ++k) s[k] += v[k];
      }
      return s;
    };
    if (n < forall_serial_below) {
      for (std::size_t c = 0; c < chunks; ++c) {
        const Sums<K> s = chunk_sum(c);
        for (int k = 0; k < K; ++k) total[k] += s[k];
      }
    } else {
      std::vector<Sums<K>> partial(chunks);
#pragma omp parallel for schedule(static)
      for (std::ptrdiff_t c = 0; c < static_cast<std::ptrdiff_t>(chunks); ++c)
        partial[std::size_t(c)] = chunk_sum(std::size_t(c));
      for (const Sums<K>& s : partial)
        for (int k = 0; k < K; ++k) total[k] += s[k];
    }
#endif
    return total;
  }

 private:
  double* slots_;  // GPU: 2 x 32 x team_max_sums doubles of static shared memory
  void* shared_;
  unsigned parity_ = 0;
};

#if defined(__CUDACC__)
namespace detail {
template <class Body>
__global__ void __launch_bounds__(team_max_threads) team_kernel(Body body) {
  __shared__ double slots[2 * 32 * team_max_sums];
  extern __shared__ double team_dynamic_shared[];
  Team team(slots, team_dynamic_shared);
  body(team);
}
}  // namespace detail
#endif

// The most dynamic shared memory [bytes] one team may ask for on this backend (0 on the CPU: a
// CPU team's "shared" memory is plain host memory, and callers should use their own arrays).
inline std::size_t team_max_shared_bytes(const Backend& backend) {
  if (!backend.is_cuda()) return 0;
#if defined(__CUDACC__)
  int bytes = 0;
  COSIM_CUDA_CHECK(
      cudaDeviceGetAttribute(&bytes, cudaDevAttrMaxSharedMemoryPerBlockOptin, backend.device()));
  const std::size_t reserved = 2 * 32 * team_max_sums * sizeof(double);
  return std::size_t(bytes) > reserved ? std::size_t(bytes) - reserved : 0;
#else
  throw InternalError(
      "cosim::team_max_shared_bytes called with the CUDA backend from a source compiled without "
      "nvcc: list the file in cosim_kernel_sources() in its CMakeLists.txt");
#endif
}

// Runs body(team) on one team of `threads` threads (CUDA: a multiple of 32, at most 1,024; the
// CPU ignores it) with `shared_bytes` of team memory. Asynchronous on CUDA (backend.stream()).
template <class Body>
void run_team(const Backend& backend, unsigned threads, std::size_t shared_bytes, Body body) {
  if (backend.is_cuda()) {
#if defined(__CUDACC__)
    if (threads == 0 || threads > team_max_threads || threads % 32 != 0)
      throw InternalError("run_team: threads must be a multiple of 32 from 32 to 1024");
    if (shared_bytes > 48 * 1024)
      COSIM_CUDA_CHECK(cudaFuncSetAttribute(detail::team_kernel<Body>,
                                            cudaFuncAttributeMaxDynamicSharedMemorySize,
                                            int(shared_bytes)));
    detail::team_kernel<<<1, threads, shared_bytes, static_cast<cudaStream_t>(backend.stream())>>>(
        body);
    COSIM_CUDA_CHECK_LAUNCH();
    return;
#else
    throw InternalError(
        "cosim::run_team called with the CUDA backend from a source compiled without nvcc: list "
        "the file in cosim_kernel_sources() in its CMakeLists.txt");
#endif
  }
  (void)threads;  // the CPU team is the calling thread (with OpenMP inside its loops)
  std::vector<double> shared((shared_bytes + sizeof(double) - 1) / sizeof(double));
  Team team(nullptr, shared.data());
  body(team);
}

}  // namespace cosim
