// What the two neighbour loops read: the step's parameters, the state's raw arrays, the packed
// record a particle shows its neighbours, the pair kernel of each loop variant, failure codes.
// Included by the solver's own sources only (sph_solver/src).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/host_device.hpp"
#include "cosim/sph/atomics.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/johnson_cook.hpp"
#include "cosim/sph/kernel.hpp"
#include "cosim/sph/math.hpp"
#include "cosim/sph/particles.hpp"

namespace cosim::sph::detail {

enum Failure : unsigned {
  position_not_finite = 1,
  density_not_finite,
  stress_not_finite,
  temperature_not_finite,
  velocity_not_finite,
  moved_more_than_h,
  left_domain,
  skin_exceeded,
  temperature_out_of_range,  // beyond the maximum principle's bounds (TemperatureRange)
};

inline const char* describe(unsigned code) {
  switch (code) {
    case position_not_finite:
      return "position is not finite";
    case density_not_finite:
      return "density is not finite or not positive";
    case stress_not_finite:
      return "stress is not finite";
    case temperature_not_finite:
      return "temperature is not finite";
    case velocity_not_finite:
      return "velocity or acceleration is not finite";
    case moved_more_than_h:
      return "moved more than the smoothing length in one step";
    case left_domain:
      return "left the domain [sph.domain]";
    case skin_exceeded:
      return "moved more than half the skin since the neighbour list was built";
    case temperature_out_of_range:
      return "temperature is outside the range the maximum principle allows";
  }
  return "unknown failure";
}

constexpr int max_velocity_groups = 16;

template <class Real>
struct VelocityGroups {
  int count = 0;
  Real v0[max_velocity_groups][2];
  Real gradient[max_velocity_groups][4];
};

// Everything the loops need, passed by value.
template <class Real>
struct Parameters {
  CubicSpline<Real> kernel{Real(1)};
  Real h, support2, regulariser;  // 0.01 h^2
  Real sound_speed, sound_speed2, rest_density, shear_modulus;
  Real inverse_kernel_at_dx, as_epsilon;
  int as_exponent;
  Real viscosity_alpha, viscosity_beta, xsph_epsilon, xsph_velocity_filter;
  Real conductivity, specific_heat;
  // The maximum principle's bounds with their slack (TemperatureRange; -inf / +inf: unchecked).
  Real temperature_floor, temperature_ceiling;
  Real body_x, body_y;
  Real domain_min_x, domain_min_y, domain_max_x, domain_max_y;
  bool domain_is_error;
  Real half_skin2;
  Real near_limit2;  // (skin / 4)^2: the largest displacement^2 since the near-list refresh
  double taylor_quinney;
  JohnsonCook jc;
  Modules modules;
  VelocityGroups<Real> groups;
};

// Raw pointers of the state arrays (null where a module is off).
template <class Real>
struct Fields {
  const std::uint8_t* flags;
  const std::uint8_t* velocity_group;
  Real *x, *y, *vx, *vy, *ax, *ay, *density, *mass;
  Real *sxx, *syy, *sxy, *szz, *plastic_strain, *plastic_work, *temperature;
  const Real *x_ref, *y_ref;
  const Real *x_near, *y_near;  // positions at the last near-list refresh (near lists only)
  // Set only on a step that records each particle's plastic strain rate (for an output frame).
  Real* plastic_strain_rate = nullptr;
};

// A compile-time choice of how the two neighbour loops compute (numerics.loop_variant, bench_sph
// --variant): the shipped "lean" loops (Lean, Fetch = 0) or the plain "reference" (neither),
// within round-off of each other. Lean takes the volume from the record, forms (dW/dr)/r without
// dividing by r from one 1/sqrt, and shares one reciprocal of r^2 + 0.01 h^2 between viscosity
// and conduction; Fetch is for_each_neighbour's load order (1 plain, 0 next index loaded ahead).
template <bool Lean, int Fetch>
struct LoopVariant {
  static constexpr bool lean = Lean;
  static constexpr int fetch = Fetch;
};
using LeanLoops = LoopVariant<true, 0>;
using ReferenceLoops = LoopVariant<false, 1>;

// f(LeanLoops{}) or f(ReferenceLoops{}) for the variant numerics.loop_variant names ("lean",
// "reference": compiled_loop_variants()); InputError for another name. One dispatch for every
// table of kernels compiled per variant (the solver's loops, a loop contact's).
template <class F>
decltype(auto) with_loop_variant(const std::string& name, F&& f) {
  if (name == "lean") return f(LeanLoops{});
  if (name == "reference") return f(ReferenceLoops{});
  throw InputError("sph: loop variant '" + name +
                   "' is not one of the compiled ones: lean (the default) or reference");
}

// The kernel terms of one pair at squared distance r2: (dW/dr)/r, and W when asked.
template <bool Lean, class Real>
struct PairKernel {
  Real distance;  // r (baseline) or q = r / h (lean)
  Real gradient_over_r;
  COSIM_HD PairKernel(const CubicSpline<Real>& kernel, Real r2) {
    if constexpr (Lean) {
      const Real inverse_r = reciprocal_square_root(r2);
      distance = r2 * inverse_r * kernel.inverse_h;
      gradient_over_r = kernel.gradient_over_r(distance, inverse_r);
    } else {
      distance = square_root(r2);
      gradient_over_r = kernel.derivative(distance) / distance;
    }
  }
  COSIM_HD Real value(const CubicSpline<Real>& kernel) const {
    return Lean ? kernel.value_at(distance) : kernel.value(distance);
  }
};

template <class T>
T* data_or_null(DeviceArray<T>& a) {
  return a.empty() ? nullptr : a.data();
}

template <class Real>
Fields<Real> fields_of(ParticleArrays<Real>& p) {
  return {p.flags.data(),
          p.velocity_group.data(),
          p.x.data(),
          p.y.data(),
          p.vx.data(),
          p.vy.data(),
          p.ax.data(),
          p.ay.data(),
          p.density.data(),
          p.mass.data(),
          data_or_null(p.sxx),
          data_or_null(p.syy),
          data_or_null(p.sxy),
          data_or_null(p.szz),
          data_or_null(p.plastic_strain),
          data_or_null(p.plastic_work),
          data_or_null(p.temperature),
          p.x_ref.data(),
          p.y_ref.data(),
          nullptr,
          nullptr};
}

// The packed record of a particle: sigma / rho^2 and the artificial stress R (GMS 2001).
template <class Real>
COSIM_HD PackedParticle<Real> make_packed(const Parameters<Real>& prm, Real x, Real y, Real vx,
                                          Real vy, Real mass, Real density, Real sxx, Real syy,
                                          Real sxy, Real temperature) {
  PackedParticle<Real> out{};
  out.x = x;
  out.y = y;
  out.vx = vx;
  out.vy = vy;
  out.mass = mass;
  out.density = density;
  out.temperature = temperature;
  out.volume = mass / density;
  if (!prm.modules.mechanics) return out;
  const Real pressure = prm.sound_speed2 * (density - prm.rest_density);
  const Real sigma_xx = sxx - pressure, sigma_yy = syy - pressure, sigma_xy = sxy;
  const Real inv_rho2 = Real(1) / (density * density);
  out.stress_xx = sigma_xx * inv_rho2;
  out.stress_yy = sigma_yy * inv_rho2;
  out.stress_xy = sigma_xy * inv_rho2;
  if (prm.modules.artificial_stress) {
    // Principal stresses of the in-plane sigma and the angle of the first axis.
    const Real mean = Real(0.5) * (sigma_xx + sigma_yy), half = Real(0.5) * (sigma_xx - sigma_yy);
    const Real radius = square_root(half * half + sigma_xy * sigma_xy);
    const Real s1 = mean + radius, s2 = mean - radius;
    const Real r1 = s1 > 0 ? -prm.as_epsilon * s1 * inv_rho2 : Real(0);
    const Real r2 = s2 > 0 ? -prm.as_epsilon * s2 * inv_rho2 : Real(0);
    const Real theta = Real(0.5) * arc_tangent2(sigma_xy, half);
    const Real c = cosine(theta), s = sine(theta);
    out.artificial_xx = r1 * c * c + r2 * s * s;
    out.artificial_yy = r1 * s * s + r2 * c * c;
    out.artificial_xy = (r1 - r2) * c * s;
  }
  return out;
}

COSIM_HD inline void record_failure(unsigned long long* failure, std::size_t i, unsigned code) {
  atomic_min(failure, (static_cast<unsigned long long>(i) << 8) | code);
}

#ifndef COSIM_SPH_MIN_BLOCKS
#define COSIM_SPH_MIN_BLOCKS 3
#endif
// Blocks per SM the neighbour loops' register use must allow (forall_lanes' MinBlocks).
constexpr unsigned neighbour_loop_min_blocks = COSIM_SPH_MIN_BLOCKS;
// On the CPU, the neighbour loops run on one thread below this many particles only: a particle
// walks ~30 neighbours, about a microsecond, so a few hundred outweigh an OpenMP region (at
// forall's 4,096 the coarse cut's 3,600 particles ran on one core of two).
constexpr std::size_t neighbour_loop_serial_below = 256;

}  // namespace cosim::sph::detail
