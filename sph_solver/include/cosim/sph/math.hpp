// Precision-exact math for host/device kernels: each overload calls the function of its own type,
// so a double build never goes through single-precision sqrtf/atan2f (PHYSICS.md section 8).
#pragma once

#include <math.h>

#include "cosim/core/host_device.hpp"

namespace cosim::sph {

COSIM_HD inline double square_root(double x) { return ::sqrt(x); }
COSIM_HD inline float square_root(float x) { return ::sqrtf(x); }
// 1 / sqrt(x): the GPU's rsqrt (one rounding step short of exact, about 1 ulp), 1 / sqrt on the
// CPU; both within round-off of each other.
COSIM_HD inline double reciprocal_square_root(double x) {
#if defined(__CUDA_ARCH__)
  return ::rsqrt(x);
#else
  return 1.0 / ::sqrt(x);
#endif
}
COSIM_HD inline float reciprocal_square_root(float x) {
#if defined(__CUDA_ARCH__)
  return ::rsqrtf(x);
#else
  return 1.0f / ::sqrtf(x);
#endif
}
COSIM_HD inline double power(double x, double y) { return ::pow(x, y); }
COSIM_HD inline double logarithm(double x) { return ::log(x); }
COSIM_HD inline double exponential(double x) { return ::exp(x); }
COSIM_HD inline double arc_tangent2(double y, double x) { return ::atan2(y, x); }
COSIM_HD inline float arc_tangent2(float y, float x) { return ::atan2f(y, x); }
COSIM_HD inline double cosine(double x) { return ::cos(x); }
COSIM_HD inline float cosine(float x) { return ::cosf(x); }
COSIM_HD inline double sine(double x) { return ::sin(x); }
COSIM_HD inline float sine(float x) { return ::sinf(x); }
COSIM_HD inline bool is_finite(double x) { return ::isfinite(x); }
COSIM_HD inline bool is_finite(float x) { return ::isfinite(x); }

}  // namespace cosim::sph
