// Host/device atomic minimum on 64-bit words, used to record the first failing particle.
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

}  // namespace cosim::sph
