// Markers for code that is compiled for both the CPU and, under nvcc, the GPU.
#pragma once

#if defined(__CUDACC__)
#define COSIM_HD __host__ __device__
#define COSIM_DEVICE_COMPILE 1
#else
#define COSIM_HD
#define COSIM_DEVICE_COMPILE 0
#endif

// Lambda marker for loop bodies handed to cosim::forall: `[=] COSIM_LAMBDA (std::size_t i) {...}`.
#if defined(__CUDACC__)
#define COSIM_LAMBDA __host__ __device__
#else
#define COSIM_LAMBDA
#endif
