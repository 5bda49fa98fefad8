// Host/device atomics: a minimum on 64-bit words (the first failing particle) and a flag any
// thread may raise while others read it (the near lists' fallback).
#pragma once

#include "cosim/core/host_device.hpp"

namespace cosim::sph {

COSIM_HD inline void atomic_min(unsigned long long* address, unsigned long long value) {
#if defined(__CUDA_ARCH__)
  atomicMin(address, value);
#else
  unsigned long long old = __atomic_load_n(address, __ATOMIC_RELAXED);
  while (value < old && !__atomic_compare_exchange_n(address, &old, value, true, __ATOMIC_RELAXED,
                                                     __ATOMIC_RELAXED)) {
  }
#endif
}

// Sets *flag to 1 (many threads may raise it at once).
COSIM_HD inline void raise_flag(unsigned long long* flag) {
#if defined(__CUDA_ARCH__)
  atomicExch(flag, 1ull);
#else
  __atomic_store_n(flag, 1ull, __ATOMIC_RELAXED);
#endif
}

// Whether *flag is raised (it may be raised by other threads meanwhile: either answer may be
// read). On the device a plain load: L1 is not coherent within a kernel, but the callers accept
// either answer inside the kernel that raises the flag, and a later kernel reads it afresh.
COSIM_HD inline bool flag_raised(const unsigned long long* flag) {
#if defined(__CUDA_ARCH__)
  return *flag != 0;
#else
  return __atomic_load_n(flag, __ATOMIC_RELAXED) != 0;
#endif
}

}  // namespace cosim::sph
