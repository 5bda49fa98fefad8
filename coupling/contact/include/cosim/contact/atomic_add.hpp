// Atomic addition of doubles from a forall loop body: atomicAdd on the GPU, an OpenMP atomic on
// the CPU (every project target is compiled with OpenMP).
#pragma once

#include "cosim/core/host_device.hpp"

namespace cosim::contact {

COSIM_HD inline void atomic_add(double* address, double value) {
#if defined(__CUDA_ARCH__)
  atomicAdd(address, value);  // native for double from sm_60 on
#else
#pragma omp atomic update
  *address += value;
#endif
}

}  // namespace cosim::contact
