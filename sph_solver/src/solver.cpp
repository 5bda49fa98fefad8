// The SPH step: two fused neighbour loops per leapfrog step, one source for CPU and CUDA.
//
// Per step n (positions x^n, velocities v^{n+1/2} half a step ahead, stress S^n):
//   loop A over packed_a: velocity gradient L(v^{n+1/2}) and XSPH; x^{n+1}, rho^{n+1}, S^{n+1}
//          (Jaumann rate, Johnson-Cook return, plastic heat); writes packed_b.
//   hook:  the contact adds forces and heat at x^{n+1} (optional).
//   loop B over packed_b: forces from sigma^{n+1} (+ viscosity, artificial stress), heat
//          conduction; v^{n+3/2} = v^{n+1/2} + dt a^{n+1}, T^{n+1}; writes packed_a.
// Stress is updated with the velocities of the half step (a staggered, symplectic scheme): a
// single loop that updates S and v from the same old state is unstable for elastic waves.
// The host waits for the device only every check_interval steps (dt, neighbour-list trigger,
// failure flag); on failure the last checked state is restored and replayed step by step.
#include "cosim/sph/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <type_traits>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/forall_lanes.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/stream_fork.hpp"
#include "cosim/sph/atomics.hpp"
#include "cosim/sph/johnson_cook.hpp"
#include "cosim/sph/kernel.hpp"
#include "cosim/sph/math.hpp"
#include "cosim/sph/neighbours.hpp"
#include "energies.hpp"
#include "log.hpp"
#include "neighbour_fetch.hpp"

namespace cosim::sph {

namespace {

enum Failure : unsigned {
  position_not_finite = 1,
  density_not_finite,
  stress_not_finite,
  temperature_not_finite,
  velocity_not_finite,
  moved_more_than_h,
  left_domain,
  skin_exceeded,
};

const char* describe(unsigned code) {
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

// The neighbours the loops walk: particle i's are list[offsets[i] .. ends[i]) (the full Verlet
// list: ends = offsets + 1; the near lists: their own ends and entries, same offsets). With near
// lists, loop A raises `stale` when a particle has moved more than half the near-list margin
// since their refresh (a pair may then be missing from them); from then until the next refresh
// every particle walks the full Verlet list `full_list` (the same sums: the near lists only drop
// pairs beyond the support), so an outrun near list costs speed, never a pair. The lanes of a
// particle decide together (a lane sum of their reads): loop A may raise the flag while another
// group reads it, and lanes walking different lists would miss or repeat pairs.
struct NeighbourLists {
  const std::uint32_t *offsets, *ends, *list;
  const std::uint32_t* full_list = nullptr;  // near lists only
  unsigned long long* stale = nullptr;       // near lists only
  COSIM_HD bool walk_full() const { return stale && flag_raised(stale); }
  COSIM_HD const std::uint32_t* entries(bool full) const { return full ? full_list : list; }
  COSIM_HD std::uint32_t end(std::size_t i, bool full) const {
    return full ? offsets[i + 1] : ends[i];
  }
};

// A compile-time choice of how the two neighbour loops compute (numerics.loop_variant, bench_sph
// --variant), all within round-off of the baseline: Lean takes the volume from the record, forms
// (dW/dr)/r without dividing by r from one 1/sqrt, and shares one reciprocal of r^2 + 0.01 h^2
// between viscosity and conduction; Fetch is for_each_neighbour's load order (1 plain, 0 next
// index prefetched, B >= 2 batches of B records); MinBlocks caps the registers (3: 80, 2: 128)
// of loop A, MinBlocksB those of loop B; Paired reads the records as vector pairs
// (PackedRecords::paired, set for the run); Hint prefetches each particle's list entries into L1
// before the walk.
template <bool Lean, int Fetch, unsigned MinBlocks, bool Paired = false, bool Hint = false,
          unsigned MinBlocksB = MinBlocks>
struct LoopVariant {
  static constexpr bool lean = Lean;
  static constexpr int fetch = Fetch;
  static constexpr unsigned min_blocks = MinBlocks, min_blocks_b = MinBlocksB;
  static constexpr bool paired = Paired;
  static constexpr bool hint = Hint;
};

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

// Applies f(a, b) to each pair of corresponding arrays of two states.
template <class Real, class F>
void for_each_array_pair(ParticleArrays<Real>& a, ParticleArrays<Real>& b, F&& f) {
  f(a.id, b.id);
  f(a.flags, b.flags);
  f(a.velocity_group, b.velocity_group);
  for (auto member :
       {&ParticleArrays<Real>::x, &ParticleArrays<Real>::y, &ParticleArrays<Real>::vx,
        &ParticleArrays<Real>::vy, &ParticleArrays<Real>::ax, &ParticleArrays<Real>::ay,
        &ParticleArrays<Real>::density, &ParticleArrays<Real>::mass, &ParticleArrays<Real>::sxx,
        &ParticleArrays<Real>::syy, &ParticleArrays<Real>::sxy, &ParticleArrays<Real>::szz,
        &ParticleArrays<Real>::plastic_strain, &ParticleArrays<Real>::plastic_work,
        &ParticleArrays<Real>::temperature, &ParticleArrays<Real>::x_ref,
        &ParticleArrays<Real>::y_ref})
    f(a.*member, b.*member);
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

// Loop A's contact: none (the plain kernel, which compiles no contact code), or the loop
// contact's (set_loop_contact), evaluated for a listed particle at its new position with all
// lanes of its group.
struct NoLoopContact {};

template <class Real>
COSIM_HD inline void loop_contact(const NoLoopContact&, std::size_t, Real, Real, Real,
                                  const PackedParticle<Real>&, const Lanes&) {}

template <class Real>
COSIM_HD inline void loop_contact(const contact::LoopContact& contact, std::size_t i, Real x,
                                  Real y, Real temperature, const PackedParticle<Real>& pi,
                                  const Lanes& lanes) {
  if (!contact.active || !contact.listed[i]) return;  // the same i on every lane of the group
  const contact::ParticleFromValues particle{double(lanes.from_leader(x)),
                                             double(lanes.from_leader(y)),
                                             double(pi.vx),
                                             double(pi.vy),
                                             double(pi.mass),
                                             double(lanes.from_leader(temperature))};
  contact::particle_contact(contact.inputs, contact.slot[i], i, particle, lanes);
}

// Loop A: velocity gradient, continuity, stress and plasticity, positions. speed2 and
// displacement2 (set only for the step before a check, which reduces them; null otherwise): each
// particle's v^2 and squared displacement since the neighbour build. Contact: NoLoopContact or
// contact::LoopContact (loop_contact above).
template <class Variant, class Real, class Contact>
void update_positions_and_stress(const Backend& backend, const Parameters<Real> prm, Fields<Real> f,
                                 const NeighbourLists lists, const PackedRecords<Real> in,
                                 const PackedRecords<Real> out, Real* speed2, Real* displacement2,
                                 unsigned long long* failure, std::size_t n, Real dt,
                                 unsigned lanes_per_particle, const Contact contact) {
  forall_lanes<Variant::min_blocks>(
      backend, n, lanes_per_particle,
      [=] COSIM_LAMBDA(std::size_t i, Lanes lanes) {
        const PackedParticle<Real> pi = in.template load_as<Variant::paired>(i);
        Real lxx = 0, lxy = 0, lyx = 0, lyy = 0, xsph_x = 0, xsph_y = 0;
        if (prm.modules.mechanics) {
          auto pair = [&](const PackedParticle<Real>& pj) {
            const Real dx = pi.x - pj.x, dy = pi.y - pj.y, r2 = dx * dx + dy * dy;
            if (r2 >= prm.support2 || r2 == Real(0)) return;
            const PairKernel<Variant::lean, Real> w(prm.kernel, r2);
            const Real gx = w.gradient_over_r * dx, gy = w.gradient_over_r * dy;
            const Real volume = Variant::lean ? pj.volume : pj.mass / pj.density;
            const Real dvx = pj.vx - pi.vx, dvy = pj.vy - pi.vy;
            lxx += volume * dvx * gx;
            lxy += volume * dvx * gy;
            lyx += volume * dvy * gx;
            lyy += volume * dvy * gy;
            if (prm.modules.xsph) {
              const Real weight =
                  Real(2) * pj.mass / (pi.density + pj.density) * w.value(prm.kernel);
              xsph_x += weight * dvx;
              xsph_y += weight * dvy;
            }
          };
          const bool full = lanes.sum(unsigned(lists.walk_full())) != 0u;  // one answer per group
          for_each_neighbour<Variant::fetch, Variant::paired, Variant::hint>(
              in, lists.entries(full), lists.offsets[i], lists.end(i, full), lanes,
              std::uint32_t(i), pair);
          lxx = lanes.sum(lxx);
          lxy = lanes.sum(lxy);
          lyx = lanes.sum(lyx);
          lyy = lanes.sum(lyy);
          if (prm.modules.xsph) {
            xsph_x = lanes.sum(xsph_x);
            xsph_y = lanes.sum(xsph_y);
          }
        }
        // The particle's own update (one lane), then the in-loop contact (all lanes of the group).
        struct EndOfStep {
          Real x, y, temperature;
        };
        const auto own_update = [&]() -> EndOfStep {
          const std::uint8_t flag = f.flags[i];
          Real mx = pi.vx, my = pi.vy;
          if (prm.modules.xsph && !(flag & prescribed_velocity_flag)) {
            mx += prm.xsph_epsilon * xsph_x;
            my += prm.xsph_epsilon * xsph_y;
          }
          const Real x = pi.x + dt * mx, y = pi.y + dt * my;
          if (dt * dt * (mx * mx + my * my) > prm.h * prm.h)
            record_failure(failure, i, moved_more_than_h);
          if (!is_finite(x) || !is_finite(y)) record_failure(failure, i, position_not_finite);
          if (prm.domain_is_error && !(x >= prm.domain_min_x && x <= prm.domain_max_x &&
                                       y >= prm.domain_min_y && y <= prm.domain_max_y))
            record_failure(failure, i, left_domain);
          const Real density = pi.density * (Real(1) - dt * (lxx + lyy));
          if (!(density > 0) || !is_finite(density)) record_failure(failure, i, density_not_finite);
          Real temperature = f.temperature ? f.temperature[i] : Real(0);
          Real sxx = 0, syy = 0, sxy = 0;
          if (prm.modules.deviatoric_stress) {
            sxx = f.sxx[i];
            syy = f.syy[i];
            sxy = f.sxy[i];
            Real szz = f.szz[i];
            // Jaumann rate in plane strain (Dzz = 0): dS = 2G dev(D) + Omega S - S Omega.
            const Real dxy = Real(0.5) * (lxy + lyx), spin = Real(0.5) * (lxy - lyx);
            const Real third_trace = (lxx + lyy) / Real(3);
            const Real g2 = Real(2) * prm.shear_modulus;
            const Real dsxx = g2 * (lxx - third_trace) + Real(2) * spin * sxy;
            const Real dsyy = g2 * (lyy - third_trace) - Real(2) * spin * sxy;
            const Real dsxy = g2 * dxy + spin * (syy - sxx);
            const Real dszz = -g2 * third_trace;
            sxx += dt * dsxx;
            syy += dt * dsyy;
            sxy += dt * dsxy;
            szz += dt * dszz;
            if (prm.modules.plasticity) {
              // Radial return in double; S:S counts Sxy twice (Sxy = Syx).
              const double dxx = sxx, dyy = syy, dxy2 = sxy, dzz = szz;
              const double q_trial =
                  ::sqrt(1.5 * (dxx * dxx + dyy * dyy + dzz * dzz + 2 * dxy2 * dxy2));
              const double strain = f.plastic_strain[i];
              if (f.plastic_strain_rate) f.plastic_strain_rate[i] = Real(0);
              if (q_trial > flow_stress(prm.jc, strain, 0.0, temperature)) {
                const ReturnResult ret = radial_return(prm.jc, q_trial, prm.shear_modulus, strain,
                                                       double(dt), temperature);
                const double scale = ret.flow_stress / q_trial;
                sxx = Real(dxx * scale);
                syy = Real(dyy * scale);
                sxy = Real(dxy2 * scale);
                szz = Real(dzz * scale);
                f.plastic_strain[i] = Real(strain + ret.plastic_increment);
                if (f.plastic_strain_rate)
                  f.plastic_strain_rate[i] = Real(ret.plastic_increment / double(dt));
                const double work = ret.flow_stress * ret.plastic_increment;  // [J/m3]
                f.plastic_work[i] += Real(work * double(pi.mass) / double(density));
                if (prm.modules.plastic_heat && !(flag & fixed_temperature_flag))
                  temperature +=
                      Real(prm.taylor_quinney * work / (double(density) * prm.specific_heat));
              }
            }
            if (!is_finite(sxx) || !is_finite(syy) || !is_finite(sxy) || !is_finite(szz))
              record_failure(failure, i, stress_not_finite);
            f.sxx[i] = sxx;
            f.syy[i] = syy;
            f.sxy[i] = sxy;
            f.szz[i] = szz;
          }
          if (f.temperature) {
            if (!is_finite(temperature)) record_failure(failure, i, temperature_not_finite);
            f.temperature[i] = temperature;
          }
          f.x[i] = x;
          f.y[i] = y;
          f.density[i] = density;
          const Real ux = x - f.x_ref[i], uy = y - f.y_ref[i];
          const Real displacement_squared = ux * ux + uy * uy;
          if (displacement_squared > prm.half_skin2) record_failure(failure, i, skin_exceeded);
          if (lists.stale) {  // near lists: pairs left out of them stay beyond the support
            const Real nx = x - f.x_near[i], ny = y - f.y_near[i];
            if (nx * nx + ny * ny > prm.near_limit2) raise_flag(lists.stale);
          }
          if (speed2) {  // only the step before a check (the check reduces them)
            speed2[i] = pi.vx * pi.vx + pi.vy * pi.vy;
            displacement2[i] = displacement_squared;
          }
          // The XSPH velocity filter: a share of the neighbours' mean relative velocity, every
          // step (zero for a linear velocity field inside the body: it damps the lattice's
          // zero-energy modes, not the deformation; docs/sph.md). Loop B goes on from it.
          Real vx = pi.vx, vy = pi.vy;
          if (prm.modules.xsph && !(flag & prescribed_velocity_flag)) {
            vx += prm.xsph_velocity_filter * xsph_x;
            vy += prm.xsph_velocity_filter * xsph_y;
          }
          out.template store_as<Variant::paired>(
              i, make_packed(prm, x, y, vx, vy, pi.mass, density, sxx, syy, sxy, temperature));
          return EndOfStep{x, y, temperature};
        };
        EndOfStep end{};
        if (lanes.leader()) end = own_update();
        loop_contact(contact, i, end.x, end.y, end.temperature, pi, lanes);
      },
      neighbour_loop_serial_below);
}

// A load's part of a particle's update, added after loop B's own (so that loop B with the loads
// and loop B without them followed by apply_contact_loads give the same bits): force [N/m] and
// heat rate [W/m] per unit depth; none on a prescribed velocity or a held temperature, no heat
// without a temperature field.
template <class Real>
COSIM_HD inline void add_external_load(const Parameters<Real>& prm, bool temperature_field,
                                       std::uint8_t flag, Real mass, Real force_x, Real force_y,
                                       Real heat_rate, Real dt_velocity, Real dt_temperature,
                                       Real& vx, Real& vy, Real& ax, Real& ay, Real& temperature) {
  if (prm.modules.mechanics && !(flag & prescribed_velocity_flag)) {
    const Real load_ax = force_x / mass, load_ay = force_y / mass;
    ax += load_ax;
    ay += load_ay;
    vx += dt_velocity * load_ax;
    vy += dt_velocity * load_ay;
  }
  if (temperature_field && !(flag & fixed_temperature_flag))
    temperature += dt_temperature * (heat_rate / (mass * prm.specific_heat));
}

// The end of a particle's update in loop B (and after it, apply_contact_loads): velocity,
// acceleration and temperature checked (a NaN or an infinity fails the step) and stored.
template <class Real>
COSIM_HD inline void write_velocity_and_temperature(const Parameters<Real>& prm,
                                                    const Fields<Real>& f, std::size_t i,
                                                    std::uint8_t flag,
                                                    const PackedParticle<Real>& next, Real ax,
                                                    Real ay, unsigned long long* failure) {
  if (prm.modules.mechanics) {
    if (!is_finite(next.vx) || !is_finite(next.vy)) record_failure(failure, i, velocity_not_finite);
    f.vx[i] = next.vx;
    f.vy[i] = next.vy;
    f.ax[i] = ax;
    f.ay[i] = ay;
  }
  if (f.temperature && !(flag & fixed_temperature_flag)) {
    if (!is_finite(next.temperature)) record_failure(failure, i, temperature_not_finite);
    f.temperature[i] = next.temperature;
  }
}

// Loop B's update of particle i by its group of lanes: forces and heat conduction over its
// neighbours, then its velocity and temperature with the external loads (arrays or null), stored
// in the state and in `out`. Loop B's body, and the contact beside it for the listed particles.
template <class Variant, class Real>
COSIM_HD inline void update_velocity_and_temperature(
    const Parameters<Real>& prm, const Fields<Real>& f, const NeighbourLists& lists,
    const PackedRecords<Real>& in, const PackedRecords<Real>& out, Real* external_fx,
    Real* external_fy, Real* external_heat, unsigned long long* failure, std::size_t i,
    Real dt_velocity, Real dt_temperature, const Lanes& lanes) {
  const PackedParticle<Real> pi = in.template load_as<Variant::paired>(i);
  Real ax = 0, ay = 0, heat = 0;
  const bool conduction = prm.modules.heat_conduction;
  auto pair = [&](const PackedParticle<Real>& pj) {
    const Real dx = pi.x - pj.x, dy = pi.y - pj.y, r2 = dx * dx + dy * dy;
    if (r2 >= prm.support2 || r2 == Real(0)) return;
    const PairKernel<Variant::lean, Real> w(prm.kernel, r2);
    const Real gx = w.gradient_over_r * dx, gy = w.gradient_over_r * dy;
    // lean: one reciprocal of r^2 + 0.01 h^2 for the viscosity and the conduction
    const Real inverse_regularised = Variant::lean ? Real(1) / (r2 + prm.regulariser) : Real(0);
    if (prm.modules.mechanics) {
      Real txx = pi.stress_xx + pj.stress_xx, tyy = pi.stress_yy + pj.stress_yy,
           txy = pi.stress_xy + pj.stress_xy;
      if (prm.modules.artificial_stress) {
        const Real ratio = w.value(prm.kernel) * prm.inverse_kernel_at_dx;
        Real fn = ratio;
        for (int e = 1; e < prm.as_exponent; ++e) fn *= ratio;
        txx += fn * (pi.artificial_xx + pj.artificial_xx);
        tyy += fn * (pi.artificial_yy + pj.artificial_yy);
        txy += fn * (pi.artificial_xy + pj.artificial_xy);
      }
      if (prm.modules.artificial_viscosity) {
        const Real approach = (pi.vx - pj.vx) * dx + (pi.vy - pj.vy) * dy;
        if (approach < 0) {
          const Real mu = Variant::lean ? prm.h * approach * inverse_regularised
                                        : prm.h * approach / (r2 + prm.regulariser);
          const Real viscosity =
              (-prm.viscosity_alpha * prm.sound_speed * mu + prm.viscosity_beta * mu * mu) *
              Real(2) / (pi.density + pj.density);
          txx -= viscosity;
          tyy -= viscosity;
        }
      }
      ax += pj.mass * (txx * gx + txy * gy);
      ay += pj.mass * (txy * gx + tyy * gy);
    }
    if (conduction) {
      if constexpr (Variant::lean)
        heat += pj.volume * (pi.temperature - pj.temperature) * (dx * gx + dy * gy) *
                inverse_regularised;
      else
        heat += pj.mass / pj.density * (pi.temperature - pj.temperature) * (dx * gx + dy * gy) /
                (r2 + prm.regulariser);
    }
  };
  const bool full = lanes.sum(unsigned(lists.walk_full())) != 0u;  // one answer per group
  for_each_neighbour<Variant::fetch, Variant::paired, Variant::hint>(
      in, lists.entries(full), lists.offsets[i], lists.end(i, full), lanes, std::uint32_t(i), pair);
  if (prm.modules.mechanics) {
    ax = lanes.sum(ax);
    ay = lanes.sum(ay);
  }
  if (conduction) heat = lanes.sum(heat);
  if (!lanes.leader()) return;  // the particle's own update: one lane
  const std::uint8_t flag = f.flags[i];
  PackedParticle<Real> next = pi;
  if (prm.modules.mechanics) {
    if (prm.modules.body_force) {
      ax += prm.body_x;
      ay += prm.body_y;
    }
    if (flag & prescribed_velocity_flag) {
      const int g = f.velocity_group[i];
      const Real* grad = prm.groups.gradient[g];
      next.vx = prm.groups.v0[g][0] + grad[0] * pi.x + grad[1] * pi.y;
      next.vy = prm.groups.v0[g][1] + grad[2] * pi.x + grad[3] * pi.y;
      ax = ay = 0;
    } else {
      next.vx = pi.vx + dt_velocity * ax;
      next.vy = pi.vy + dt_velocity * ay;
    }
  }
  if (f.temperature && !(flag & fixed_temperature_flag)) {
    const Real rate = Real(2) * prm.conductivity * heat / (pi.density * prm.specific_heat);
    next.temperature = pi.temperature + dt_temperature * rate;
  }
  if (external_fx || external_heat) {
    const Real fx = external_fx ? external_fx[i] : Real(0);
    const Real fy = external_fx ? external_fy[i] : Real(0);
    const Real q = external_heat ? external_heat[i] : Real(0);
    add_external_load(prm, f.temperature != nullptr, flag, pi.mass, fx, fy, q, dt_velocity,
                      dt_temperature, next.vx, next.vy, ax, ay, next.temperature);
    // The loads are used: zero them for the next step's hook (no memsets between the
    // loops; only where set: nearly every particle has none, and its stores are saved).
    if (fx != Real(0) || fy != Real(0)) {
      external_fx[i] = 0;
      external_fy[i] = 0;
    }
    if (q != Real(0)) external_heat[i] = 0;
  }
  write_velocity_and_temperature(prm, f, i, flag, next, ax, ay, failure);
  out.template store_as<Variant::paired>(i, next);
}

// Loop B: forces and heat conduction; velocities and temperatures. skip (null: none): particles
// with skip[i] != 0 are left to the contact beside the loop (contact_and_velocity_update).
template <class Variant, class Real>
void update_velocities_and_temperatures(const Backend& backend, const Parameters<Real> prm,
                                        Fields<Real> f, const NeighbourLists lists,
                                        const PackedRecords<Real> in, const PackedRecords<Real> out,
                                        Real* external_fx, Real* external_fy, Real* external_heat,
                                        const std::uint32_t* skip, unsigned long long* failure,
                                        std::size_t n, Real dt_velocity, Real dt_temperature,
                                        unsigned lanes_per_particle) {
  forall_lanes<Variant::min_blocks_b>(
      backend, n, lanes_per_particle,
      [=] COSIM_LAMBDA(std::size_t i, Lanes lanes) {
        if (skip && skip[i]) return;  // the same i on every lane of the group
        update_velocity_and_temperature<Variant>(prm, f, lists, in, out, external_fx, external_fy,
                                                 external_heat, failure, i, dt_velocity,
                                                 dt_temperature, lanes);
      },
      neighbour_loop_serial_below);
}

// The contact beside loop B (LoopContactPlacement::beside_velocity_loop), on the side stream:
// particle_contact for each listed particle with the values loop A left in its records (loop B
// only reads them; it writes the other records and the state arrays, which the contact does not
// read), adding to the contact's load arrays (loop B does not read them either).
void contact_beside_velocity_loop(const Backend& side, const contact::LoopContact contact,
                                  const PackedRecords<double> after_positions) {
  forall_lanes(side, contact.size, contact.lanes, [=] COSIM_LAMBDA(std::size_t k, Lanes lanes) {
    const std::size_t i = contact.indices[k];
    const PackedParticle<double> p = after_positions.load(i);
    const contact::ParticleFromValues particle{p.x, p.y, p.vx, p.vy, p.mass, p.temperature};
    contact::particle_contact(contact.inputs, k, i, particle, lanes);
  });
}

// The contact beside loop B with the listed particles' loop B update in the same pass (the
// contact's loads final at the contact, LoopContact::loads_final; loop B skips these particles):
// a group of max(contact lanes, loop B's) per listed particle does particle_contact with all its
// lanes, then loop B's update with its first lanes_per_particle (Lanes::first: loop B's sums to
// the bit), the loads added and zeroed as loop B adds a hook's. No pass after loop B.
template <class Variant>
void contact_and_velocity_update(const Backend& side, const Parameters<double> prm,
                                 Fields<double> f, const NeighbourLists lists,
                                 const PackedRecords<double> in, const PackedRecords<double> out,
                                 const contact::LoopContact contact, double* load_x, double* load_y,
                                 double* load_heat, unsigned long long* failure, double dt,
                                 unsigned lanes_per_particle) {
  const unsigned group = std::max(contact.lanes, lanes_per_particle);
  forall_lanes(side, contact.size, group, [=] COSIM_LAMBDA(std::size_t k, Lanes lanes) {
    const std::size_t i = contact.indices[k];
    const PackedParticle<double> p = in.template load_as<Variant::paired>(i);
    const contact::ParticleFromValues particle{p.x, p.y, p.vx, p.vy, p.mass, p.temperature};
    contact::particle_contact(contact.inputs, k, i, particle, lanes);
    if (lanes.rank >= lanes_per_particle) return;
    update_velocity_and_temperature<Variant>(prm, f, lists, in, out, load_x, load_y, load_heat,
                                             failure, i, dt, dt, lanes.first(lanes_per_particle));
  });
}

// After loop B and the contact beside it: the loads of the listed particles added to their
// velocities, accelerations and temperatures as loop B adds a hook's (add_external_load: the
// same bits), in the state arrays and in the records loop B wrote; the loads zeroed.
void apply_contact_loads(const Backend& backend, const Parameters<double> prm, Fields<double> f,
                         const PackedRecords<double> records, const contact::LoopContact contact,
                         double* load_x, double* load_y, double* load_heat,
                         unsigned long long* failure, double dt) {
  forall(backend, contact.size, [=] COSIM_LAMBDA(std::size_t k) {
    const std::size_t i = contact.indices[k];
    const double fx = load_x[i], fy = load_y[i], q = load_heat ? load_heat[i] : 0.0;
    if (fx == 0.0 && fy == 0.0 && q == 0.0) return;  // listed, not in contact
    const std::uint8_t flag = f.flags[i];
    PackedParticle<double> next = records.load(i);
    double ax = prm.modules.mechanics ? f.ax[i] : 0.0, ay = prm.modules.mechanics ? f.ay[i] : 0.0;
    add_external_load(prm, f.temperature != nullptr, flag, next.mass, fx, fy, q, dt, dt, next.vx,
                      next.vy, ax, ay, next.temperature);
    load_x[i] = 0;
    load_y[i] = 0;
    if (load_heat) load_heat[i] = 0;
    write_velocity_and_temperature(prm, f, i, flag, next, ax, ay, failure);
    records.store(i, next);
  });
}

// Packs the state arrays into the record the loops read (after a sort or a restore).
template <class Real>
void pack_state(const Backend& backend, const Parameters<Real> prm, Fields<Real> f,
                const PackedRecords<Real> out, std::size_t n) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    const bool stress = f.sxx != nullptr;
    out.store(i,
              make_packed(prm, f.x[i], f.y[i], f.vx[i], f.vy[i], f.mass[i], f.density[i],
                          stress ? f.sxx[i] : Real(0), stress ? f.syy[i] : Real(0),
                          stress ? f.sxy[i] : Real(0), f.temperature ? f.temperature[i] : Real(0)));
  });
}

template <class T>
void permute(const Backend& backend, DeviceArray<T>& array, DeviceArray<T>& scratch,
             const std::uint32_t* order, std::size_t n) {
  if (array.empty()) return;
  if (scratch.size() != array.size()) scratch = DeviceArray<T>(backend, array.size());
  T* destination = scratch.data();
  const T* source = array.data();
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) { destination[i] = source[order[i]]; });
  std::swap(array, scratch);
}

template <class Real>
void copy_positions(const Backend& backend, const Real* x, const Real* y, Real* x_ref, Real* y_ref,
                    std::size_t n) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    x_ref[i] = x[i];
    y_ref[i] = y[i];
  });
}

// The snapshot of the fields the step changes, in one launch and without a host wait (a
// DeviceArray copy synchronises: ~20 of them per check would cost more than the steps at 4k).
template <class Real>
void copy_step_fields(const Backend& backend, Fields<Real> to, Fields<Real> from, std::size_t n) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    to.x[i] = from.x[i];
    to.y[i] = from.y[i];
    to.vx[i] = from.vx[i];
    to.vy[i] = from.vy[i];
    to.ax[i] = from.ax[i];
    to.ay[i] = from.ay[i];
    to.density[i] = from.density[i];
    if (from.sxx) {
      to.sxx[i] = from.sxx[i];
      to.syy[i] = from.syy[i];
      to.sxy[i] = from.sxy[i];
      to.szz[i] = from.szz[i];
    }
    if (from.plastic_strain) {
      to.plastic_strain[i] = from.plastic_strain[i];
      to.plastic_work[i] = from.plastic_work[i];
    }
    if (from.temperature) to.temperature[i] = from.temperature[i];
  });
}

// When a step's dt differs from the one the last kick assumed, the opening half kick is
// corrected: v += (dt_new - dt_old) / 2 a (exact variable-step kick-drift-kick), in the state and
// in the packed record loop A reads.
template <class Real>
void correct_kick(const Backend& backend, Fields<Real> f, const PackedRecords<Real> packed,
                  std::size_t n, Real half_change) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    f.vx[i] += half_change * f.ax[i];
    f.vy[i] += half_change * f.ay[i];
    packed.store_velocity(i, f.vx[i], f.vy[i]);
  });
}

template <class Real>
void copy_array(const Backend& backend, Real* to, const Real* from, std::size_t n) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) { to[i] = from[i]; });
}

// The near lists: of each particle's Verlet list (radius 2h + skin) the entries closer than
// 2h + margin now (margin = near_margin_over_skin x skin), in the list's order, so the loops'
// sums are bitwise those of the full list while no particle moves more than margin / 2 from here
// (loop A checks it), and the positions they were taken at. On a square lattice at h = 1.5 dx
// with a 0.3 dx skin and margin 0.15 dx that is 28 of the 36 listed pairs: the other 8
// (r = sqrt(10) dx) cost a full iteration each and contribute nothing.
template <class Real>
void refresh_near_lists(const Backend& backend, const Real* x, const Real* y,
                        const std::uint32_t* offsets, const std::uint32_t* list,
                        std::uint32_t* near_list, std::uint32_t* near_end,
                        std::uint32_t* near_count, Real* x_near, Real* y_near, Real near_radius2,
                        std::size_t n) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    const Real xi = x[i], yi = y[i];
    const std::uint32_t begin = offsets[i], end = offsets[i + 1];
    std::uint32_t at = begin;
    for (std::uint32_t k = begin; k < end; ++k) {
      const std::uint32_t j = list[k];
      const Real dx = xi - x[j], dy = yi - y[j];
      if (dx * dx + dy * dy < near_radius2) near_list[at++] = j;
    }
    near_end[i] = at;
    near_count[i] = at - begin;
    x_near[i] = xi;
    y_near[i] = yi;
  });
}

// What numerics.loop_variant asks for: '+'-joined words (lean, prefetch, batch2, batch4, cap128,
// pairs, hint, near) or "baseline"; near is a run-time switch, the rest pick a compiled
// LoopVariant.
struct LoopChoice {
  bool lean = false, near = false, paired = false, hint = false;
  int fetch = 1;
  unsigned min_blocks = neighbour_loop_min_blocks, min_blocks_b = neighbour_loop_min_blocks;
};

LoopChoice parse_loop_variant(const std::string& text) {
  LoopChoice c;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t plus = text.find('+', start);
    const std::string word =
        text.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    if (word == "baseline")
      ;  // the defaults: "baseline+near" is the baseline's arithmetic on near lists
    else if (word == "lean")
      c.lean = true;
    else if (word == "near")
      c.near = true;
    else if (word == "prefetch")
      c.fetch = 0;
    else if (word == "batch2")
      c.fetch = 2;
    else if (word == "batch4")
      c.fetch = 4;
    else if (word == "cap128")
      c.min_blocks = c.min_blocks_b = 2;
    else if (word == "capb128")
      c.min_blocks_b = 2;
    else if (word == "pairs")
      c.paired = true;
    else if (word == "hint")
      c.hint = true;
    else
      throw InputError("sph: loop variant '" + text + "': unknown word '" + word +
                       "' (baseline, or lean, prefetch, batch2, batch4, cap128, capb128, pairs, "
                       "hint, near joined by +)");
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return c;
}

// The two loops of one compiled variant.
template <class Real>
struct LoopKernels {
  void (*positions_and_stress)(const Backend&, Parameters<Real>, Fields<Real>, NeighbourLists,
                               PackedRecords<Real>, PackedRecords<Real>, Real*, Real*,
                               unsigned long long*, std::size_t, Real, unsigned, NoLoopContact);
  // The same with the loop contact (double only; null for float).
  void (*positions_stress_and_contact)(const Backend&, Parameters<Real>, Fields<Real>,
                                       NeighbourLists, PackedRecords<Real>, PackedRecords<Real>,
                                       Real*, Real*, unsigned long long*, std::size_t, Real,
                                       unsigned, contact::LoopContact);
  void (*velocities_and_temperatures)(const Backend&, Parameters<Real>, Fields<Real>,
                                      NeighbourLists, PackedRecords<Real>, PackedRecords<Real>,
                                      Real*, Real*, Real*, const std::uint32_t*,
                                      unsigned long long*, std::size_t, Real, Real, unsigned);
  // The contact beside loop B with the listed particles' loop B update (double only; null for
  // float).
  void (*contact_and_velocity_update)(const Backend&, Parameters<double>, Fields<double>,
                                      NeighbourLists, PackedRecords<double>, PackedRecords<double>,
                                      contact::LoopContact, double*, double*, double*,
                                      unsigned long long*, double, unsigned);
};

template <class Real, bool Lean, int Fetch, unsigned MinBlocks, bool Paired = false,
          bool Hint = false, unsigned MinBlocksB = MinBlocks>
bool pick(const LoopChoice& c, LoopKernels<Real>& out) {
  if (c.lean != Lean || c.fetch != Fetch || c.min_blocks != MinBlocks ||
      c.min_blocks_b != MinBlocksB || c.paired != Paired || c.hint != Hint)
    return false;
  using V = LoopVariant<Lean, Fetch, MinBlocks, Paired, Hint, MinBlocksB>;
  if constexpr (std::is_same_v<Real, double>)
    out = {&update_positions_and_stress<V, Real, NoLoopContact>,
           &update_positions_and_stress<V, Real, contact::LoopContact>,
           &update_velocities_and_temperatures<V, Real>, &contact_and_velocity_update<V>};
  else
    out = {&update_positions_and_stress<V, Real, NoLoopContact>, nullptr,
           &update_velocities_and_temperatures<V, Real>, nullptr};
  return true;
}

// The compiled variants (each is two more kernels per precision: keep the list short); the
// names compiled_loop_variants() lists, in the same order.
template <class Real>
LoopKernels<Real> select_loops(const LoopChoice& c, const std::string& text) {
  constexpr unsigned cap80 = neighbour_loop_min_blocks;
  constexpr bool lean = true, pairs = true, hint = true;
  LoopKernels<Real> k{};
  if (pick<Real, !lean, 1, cap80>(c, k) ||                   // baseline
      pick<Real, !lean, 2, cap80>(c, k) ||                   // batch2
      pick<Real, !lean, 1, cap80, !pairs, hint>(c, k) ||     // hint
      pick<Real, lean, 1, cap80>(c, k) ||                    // lean
      pick<Real, lean, 1, 2>(c, k) ||                        // lean+cap128
      pick<Real, lean, 1, cap80, !pairs, !hint, 2>(c, k) ||  // lean+capb128
      pick<Real, lean, 1, cap80, !pairs, hint>(c, k) ||      // lean+hint
      pick<Real, lean, 0, cap80>(c, k) ||                    // lean+prefetch
      pick<Real, lean, 0, 2>(c, k) ||                        // lean+prefetch+cap128
      pick<Real, lean, 0, cap80, !pairs, hint>(c, k) ||      // lean+prefetch+hint
      pick<Real, lean, 0, cap80, !pairs, hint, 2>(c, k) ||   // lean+prefetch+hint+capb128
      pick<Real, lean, 2, cap80>(c, k) ||                    // lean+batch2
      pick<Real, lean, 2, 2>(c, k) ||                        // lean+batch2+cap128
      pick<Real, lean, 4, 2>(c, k) ||                        // lean+batch4+cap128
      pick<Real, lean, 1, cap80, pairs>(c, k) ||             // lean+pairs
      pick<Real, lean, 0, cap80, pairs, hint>(c, k) ||       // lean+pairs+prefetch+hint
      pick<Real, lean, 2, 2, pairs>(c, k))                   // lean+pairs+batch2+cap128
    return k;
  std::string names;
  for (const std::string& name : compiled_loop_variants())
    names += (names.empty() ? "" : ", ") + name;
  throw InputError("sph: loop variant '" + text + "' is not compiled; the compiled ones are " +
                   names + ", each also with +near");
}

// Lanes per particle: on the GPU enough that n x lanes threads fill it (about 2^18 threads:
// 132 SMs x 2048), at most 16 (32 lanes leave most idle at ~36 neighbours and spend more on the
// sums); a small problem otherwise leaves most SMs idle and each thread walks ~36 neighbours with
// dependent loads (latency, not bandwidth). Measured on the H200: 4k best at 16, 150k at 2,
// 600k and more at 1.
unsigned lanes_for(int requested, std::size_t n, const Backend& backend) {
  if (requested < 0 || (requested != 0 && !is_lane_count(unsigned(requested))))
    throw InputError(
        "sph: lanes_per_particle must be 0 (automatic) or a power of two from 1 to "
        "32, not " +
        std::to_string(requested));
  if (!backend.is_cuda()) return 1;
  if (requested > 0) return unsigned(requested);
  unsigned lanes = 1;
  while (lanes < 16 && double(n) * lanes < double(1u << 18)) lanes *= 2;
  return lanes;
}

template <class T>
DeviceArray<T> upload(const Backend& backend, const std::vector<T>& host) {
  return DeviceArray<T>(backend, std::span<const T>(host));
}

template <class Real>
DeviceArray<Real> upload_as(const Backend& backend, const std::vector<double>& host) {
  std::vector<Real> converted(host.begin(), host.end());
  return DeviceArray<Real>(backend, std::span<const Real>(converted));
}

template <class T>
std::vector<double> download_as_double(const DeviceArray<T>& a, std::size_t n) {
  std::vector<double> out(n, 0.0);
  if (a.empty()) return out;
  const auto host = a.to_host();
  for (std::size_t i = 0; i < n; ++i) out[i] = double(host[i]);
  return out;
}

}  // namespace

const std::vector<std::string>& compiled_loop_variants() {
  static const std::vector<std::string> names = {"baseline",
                                                 "batch2",
                                                 "hint",
                                                 "lean",
                                                 "lean+cap128",
                                                 "lean+capb128",
                                                 "lean+hint",
                                                 "lean+prefetch",
                                                 "lean+prefetch+cap128",
                                                 "lean+prefetch+hint",
                                                 "lean+prefetch+hint+capb128",
                                                 "lean+batch2",
                                                 "lean+batch2+cap128",
                                                 "lean+batch4+cap128",
                                                 "lean+pairs",
                                                 "lean+pairs+prefetch+hint",
                                                 "lean+pairs+batch2+cap128"};
  return names;
}

template <class Real>
struct Solver<Real>::State {
  State(const Config& c, const Backend& b)
      : shared_config(share_config(c)), config(*shared_config), backend(b) {}
  std::shared_ptr<const Config> shared_config;
  const Config& config;
  Backend backend;
  Parameters<Real> prm;
  ParticleArrays<Real> particles, scratch, snapshot;
  DeviceArray<Real> packed_a, packed_b;  // PackedRecords storage, packed_fields x particles
  DeviceArray<Real> speed2, displacement2;
  // Each particle's plastic strain rate of the last step that recorded it (record_rate), in the
  // particles' order (permuted at builds), and the scratch of its permutation.
  DeviceArray<Real> plastic_strain_rate, plastic_strain_rate_scratch;
  bool record_rate = false;
  mutable DeviceArray<double> energy_scratch;       // sum_energies
  mutable DeviceArray<unsigned long long> failure;  // CheckWords (the loops write it, lists() too)
  DeviceArray<Real> external_fx, external_fy, external_heat;
  std::unique_ptr<NeighbourList<Real>> neighbours;
  LoopKernels<Real> loops{};  // the compiled loop variant numerics.loop_variant picks
  bool near_lists = false;
  bool paired_records = false;  // PackedRecords::paired ("pairs" variants)
  // Near lists (numerics.loop_variant with "near"): entries, ends, counts, positions at refresh.
  DeviceArray<std::uint32_t> near_list, near_end, near_count;
  DeviceArray<Real> x_near, y_near;
  double near_margin = 0;  // [m] near radius 2h + near_margin
  double near_travel = 0;  // [m] bound on any particle's displacement since the refresh
  double near_speed = 0;   // [m/s] the largest speed at the last check
  std::vector<DeviceArray<Real>> partner_arrays, partner_scratch, partner_snapshot;
  Hook hook;
  LoopContactHook loop_contact;                // plan and finish, or neither
  std::unique_ptr<StreamFork> contact_stream;  // the side stream of a contact beside loop B
  SolverStatistics statistics;
  std::size_t count = 0;
  unsigned lanes = 1;  // GPU threads per particle in the neighbour loops (lanes_per_particle)
  // The stored velocity is v(t) + last_kick_dt / 2 a(t): the kick assumed the next step's dt.
  double time = 0, dt = 0, last_kick_dt = 0, initial_max_speed = 0;
  std::int64_t steps = 0;
  int steps_since_check = 0, steps_until_check = 1;
  bool started = false, reordered_since_snapshot = true;
  // The last checked (good) state.
  std::size_t snapshot_count = 0;
  double snapshot_time = 0, snapshot_dt = 0, snapshot_kick_dt = 0;
  std::int64_t snapshot_steps = 0;

  Fields<Real> fields() {
    Fields<Real> f = fields_of(particles);
    if (near_lists) {
      f.x_near = x_near.data();
      f.y_near = y_near.data();
    }
    if (record_rate) f.plastic_strain_rate = plastic_strain_rate.data();
    return f;
  }

  // The energies of particles [begin, end) in the current order, summed on the backend.
  Energies energies_of(std::size_t begin, std::size_t end) const {
    const Fields<Real> f = fields_of(const_cast<ParticleArrays<Real>&>(particles));
    const Config& c = config;
    const EnergyInputs<Real> in{f.mass,
                                f.density,
                                f.vx,
                                f.vy,
                                f.ax,
                                f.ay,
                                f.sxx,
                                f.syy,
                                f.sxy,
                                f.szz,
                                f.plastic_work,
                                f.temperature,
                                last_kick_dt,
                                c.material.shear_modulus(),
                                c.material.bulk_modulus(),
                                c.material.sound_speed() * c.material.sound_speed(),
                                c.material.density,
                                c.material.specific_heat,
                                c.initial_temperature,
                                c.modules.mechanics};
    return sum_energies(backend, in, begin, end, energy_scratch);
  }
  PackedRecords<Real> records(DeviceArray<Real>& storage) const {
    return {storage.data(), storage.size() / packed_fields, paired_records};
  }

  double stable_dt(double max_speed) const { return stable_time_step(config, max_speed); }

  void rebuild_neighbours() {
    const auto begin = std::chrono::steady_clock::now();
    const std::size_t inside = neighbours->sort(particles.x.data(), particles.y.data(), count);
    if (inside < count) {
      if (!config.domain.remove_leaving) {
        const std::uint32_t k = neighbours->first_outside();
        throw NumericalError(particle_message(k, "left the domain [sph.domain]"));
      }
      statistics.removed_particles += count - inside;
      std::ostringstream message;
      message << "sph: removed " << count - inside
              << " particle(s) that left the domain at t = " << time << " s";
      log_info(message.str());
    }
    const std::uint32_t* order = neighbours->order();
    for_each_array_pair(particles, scratch,
                        [&](auto& a, auto& b) { permute(backend, a, b, order, count); });
    for (std::size_t k = 0; k < partner_arrays.size(); ++k)
      permute(backend, partner_arrays[k], partner_scratch[k], order, count);
    permute(backend, plastic_strain_rate, plastic_strain_rate_scratch, order, count);
    if (inside < count) {  // the particles that left, now at the end: what they take with them
      const Energies gone = energies_of(inside, count);
      statistics.removed_energy.kinetic += gone.kinetic;
      statistics.removed_energy.elastic += gone.elastic;
      statistics.removed_energy.plastic_work += gone.plastic_work;
      statistics.removed_energy.thermal += gone.thermal;
    }
    count = inside;
    neighbours->build(
        particles.x.data(), particles.y.data(), count,
        Real(2 * config.smoothing_length() + config.numerics.skin_over_dx * config.dx));
    copy_positions(backend, particles.x.data(), particles.y.data(), particles.x_ref.data(),
                   particles.y_ref.data(), count);
    if (near_lists) {
      refresh_near();
      statistics.near_pairs = reduce_sum(backend, near_count.data(), count);  // synchronises
    }
    backend.synchronize();
    reordered_since_snapshot = true;
    statistics.neighbour_builds += 1;
    statistics.neighbour_pairs = neighbours->pair_count();
    statistics.neighbour_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  }

  // Takes the near lists from the Verlet list at the current positions (no host wait).
  void refresh_near() {
    if (near_list.size() < neighbours->pair_count())
      near_list = DeviceArray<std::uint32_t>(backend, neighbours->pair_count());
    const double radius = 2 * config.smoothing_length() + near_margin;
    refresh_near_lists(backend, particles.x.data(), particles.y.data(), neighbours->offsets(),
                       neighbours->neighbours(), near_list.data(), near_end.data(),
                       near_count.data(), x_near.data(), y_near.data(), Real(radius * radius),
                       count);
    near_travel = 0;
    statistics.near_refreshes += 1;
  }

  // The lists the loops walk.
  NeighbourLists lists() const {
    const std::uint32_t* offsets = neighbours->offsets();
    if (near_lists)
      return {offsets, near_end.data(), near_list.data(), neighbours->neighbours(),
              failure.data() + 1};
    return {offsets, offsets + 1, neighbours->neighbours()};
  }

  std::string particle_message(std::uint32_t index, const std::string& what) const {
    std::uint32_t id = 0;
    Real x = 0, y = 0;
    copy_bytes(&id, MemorySpace::host, particles.id.data() + index, memory_space(backend),
               sizeof(id), backend);
    copy_bytes(&x, MemorySpace::host, particles.x.data() + index, memory_space(backend), sizeof(x),
               backend);
    copy_bytes(&y, MemorySpace::host, particles.y.data() + index, memory_space(backend), sizeof(y),
               backend);
    std::ostringstream s;
    s.precision(9);
    s << "sph: step " << steps << " (t = " << time << " s): particle id " << id << " at (" << x
      << ", " << y << ") m " << what;
    return s.str();
  }

  void take_snapshot() {
    if (reordered_since_snapshot) {  // ids, flags, masses, reference positions: after a sort
      for_each_array_pair(snapshot, particles, [](auto& a, auto& b) { a.copy_from(b); });
      reordered_since_snapshot = false;
    } else {
      copy_step_fields(backend, fields_of(snapshot), fields(), count);
    }
    for (std::size_t k = 0; k < partner_arrays.size(); ++k)
      copy_array(backend, partner_snapshot[k].data(), partner_arrays[k].data(), count);
    snapshot_count = count;
    snapshot_time = time;
    snapshot_dt = dt;
    snapshot_kick_dt = last_kick_dt;
    snapshot_steps = steps;
  }

  void restore_snapshot() {
    for_each_array_pair(particles, snapshot, [](auto& a, auto& b) { a.copy_from(b); });
    for (std::size_t k = 0; k < partner_arrays.size(); ++k)
      partner_arrays[k].copy_from(partner_snapshot[k]);
    count = snapshot_count;
    time = snapshot_time;
    dt = snapshot_dt;
    last_kick_dt = snapshot_kick_dt;
    steps = snapshot_steps;
    pack_state(backend, prm, fields(), records(packed_a), count);
    near_travel = std::numeric_limits<double>::infinity();  // refresh at the next step
    clear_failure();
  }

  // The words the host reads at each check, in one array so that one copy (one synchronisation)
  // reads them all: [0] the first failure (atomic minimum of index << 8 | code; ~0: none), [1] the
  // near lists' fallback flag (NeighbourLists::stale; 0: lowered), [2] and [3] the largest v^2 and
  // squared displacement of the last step (Real, reduced on the device just before the copy).
  static constexpr std::size_t check_word_count = 4;
  struct CheckWords {
    unsigned long long failure, near_stale;
    double max_speed2, max_displacement2;
  };

  void clear_failure() {  // and lower the fallback flag (after a restore the lists are refreshed)
    const unsigned long long words[check_word_count] = {~0ull, 0ull, 0ull, 0ull};
    failure.copy_from_host(std::span<const unsigned long long>(words, check_word_count));
  }

  void lower_near_stale() {
    const unsigned long long lowered = 0;
    copy_bytes(failure.data() + 1, memory_space(backend), &lowered, MemorySpace::host,
               sizeof(lowered), backend);
  }

  // The load arrays the hook or the loop contact add to, once: zero from here on between steps
  // (loop B zeroes what it used).
  void allocate_loads() {
    if (!external_fx.empty()) return;
    const std::size_t n = particles.x.size();
    external_fx = DeviceArray<Real>(backend, n);
    external_fy = DeviceArray<Real>(backend, n);
    external_heat = DeviceArray<Real>(backend, n);
    zero_loads();
  }

  void zero_loads() {
    external_fx.set_zero();
    external_fy.set_zero();
    external_heat.set_zero();
  }

  // with_maxima: reduce speed2 and displacement2 into words 2 and 3 first (the last step wrote
  // them: one_step's before_check).
  CheckWords read_check_words(bool with_maxima = false) const {
    static_assert(sizeof(Real) <= sizeof(unsigned long long));
    if (with_maxima && count > 0) {
      reduce_max_on_device(backend, speed2.data(), count,
                           reinterpret_cast<Real*>(failure.data() + 2));
      reduce_max_on_device(backend, displacement2.data(), count,
                           reinterpret_cast<Real*>(failure.data() + 3));
    }
    unsigned long long words[check_word_count] = {0, 0, 0, 0};
    failure.copy_to_host(std::span<unsigned long long>(words, check_word_count));
    Real maxima[2] = {0, 0};
    if (with_maxima && count > 0) {
      std::memcpy(&maxima[0], &words[2], sizeof(Real));
      std::memcpy(&maxima[1], &words[3], sizeof(Real));
    }
    return {words[0], words[1], double(maxima[0]), double(maxima[1])};
  }

  unsigned long long read_failure() const { return read_check_words().failure; }

  // before_check: the step after which check() runs (loop A then writes speed2, displacement2).
  void one_step(double step_dt, bool before_check) {
    const Real dt_real = Real(step_dt);
    if (config.modules.mechanics && step_dt != last_kick_dt)
      correct_kick(backend, fields(), records(packed_a), count,
                   Real(0.5 * (step_dt - last_kick_dt)));
    if (near_lists) {
      // Refresh before any particle can have moved margin / 2 (twice the largest speed of the
      // last check, as for the skin); loop A checks the true displacement.
      const double travel = step_dt * 2 * near_speed;
      if (near_travel + travel > 0.5 * near_margin) refresh_near();
      near_travel += travel;
    }
    const ExternalLoads<Real> load_arrays{external_fx.data(), external_fy.data(),
                                          external_heat.data()};
    // The arrays are zero here: set so at allocation, and loop B zeroes what it used.
    Real* const check_speed2 = before_check ? speed2.data() : nullptr;
    Real* const check_displacement2 = before_check ? displacement2.data() : nullptr;
    const bool beside =
        loop_contact.plan && loop_contact.placement == LoopContactPlacement::beside_velocity_loop;
    if (loop_contact.plan && !beside) {
      const contact::LoopContact contact =
          loop_contact.plan(view(), load_arrays, time + step_dt, step_dt);
      if (contact.sums) contact.sums->join();  // loop A rewrites the pair records
      loops.positions_stress_and_contact(backend, prm, fields(), lists(), records(packed_a),
                                         records(packed_b), check_speed2, check_displacement2,
                                         failure.data(), count, dt_real, lanes, contact);
    } else
      loops.positions_and_stress(backend, prm, fields(), lists(), records(packed_a),
                                 records(packed_b), check_speed2, check_displacement2,
                                 failure.data(), count, dt_real, lanes, NoLoopContact{});
    // Beside loop B: the plan now (the view as the hook's), the contact on the side stream.
    const contact::LoopContact side_contact =
        beside ? start_contact_beside_loop_b(load_arrays, step_dt) : contact::LoopContact{};
    if (loop_contact.finish && !beside) finish_loop_contact();
    if (hook) {
      try {
        hook(view(), load_arrays, time + step_dt, step_dt);
      } catch (...) {  // a hook that failed half way must not leave loads for a later step
        zero_loads();
        throw;
      }
    }
    // Loop B applies the hook's and the position loop's loads; those of the contact beside it
    // are applied by the contact's own pass (loads final at the contact: loop B skips the
    // listed particles) or after loop B.
    const bool loads = hook || (loop_contact.plan && !beside);
    const bool fused = side_contact.active && side_contact.loads_final;
    loops.velocities_and_temperatures(
        backend, prm, fields(), lists(), records(packed_b), records(packed_a),
        loads ? external_fx.data() : nullptr, loads ? external_fy.data() : nullptr,
        loads ? external_heat.data() : nullptr, fused ? side_contact.listed : nullptr,
        failure.data(), count, dt_real, dt_real, lanes);
    if (beside) {
      if (side_contact.active) contact_stream->join();
      finish_loop_contact();
      if (side_contact.active && !fused) apply_contact_loads_beside(side_contact, step_dt);
    }
    last_kick_dt = step_dt;
    time += step_dt;
    steps += 1;
  }

  // The loop contact's finish, once its contact is done and before its loads are used.
  void finish_loop_contact() {
    try {
      loop_contact.finish();
    } catch (...) {  // the contact added loads: they must not stay for a later step
      zero_loads();
      throw;
    }
  }

  // LoopContactPlacement::beside_velocity_loop, after loop A: the plan, and the contact of the
  // listed particles launched on the side stream: with their loop B update when the loads are
  // final at the contact (contact_and_velocity_update), else alone (contact_beside_velocity_loop,
  // its loads applied after loop B and finish).
  contact::LoopContact start_contact_beside_loop_b(const ExternalLoads<Real>& load_arrays,
                                                   double step_dt) {
    if constexpr (!std::is_same_v<Real, double>) {
      throw InternalError("sph: the contact beside the force loop needs double precision");
    } else {
      const contact::LoopContact contact =
          loop_contact.plan(view(), load_arrays, time + step_dt, step_dt);
      if (contact.active) {
        contact_stream->fork();
        // The last ordered sums before the side's contact rewrites the pair records; the main
        // stream does not wait for them.
        if (contact.sums) contact.sums->join_into(contact_stream->side());
        if (contact.loads_final)
          loops.contact_and_velocity_update(contact_stream->side(), prm, fields(), lists(),
                                            records(packed_b), records(packed_a), contact,
                                            load_arrays.force_x, load_arrays.force_y,
                                            load_arrays.heat, failure.data(), step_dt, lanes);
        else
          contact_beside_velocity_loop(contact_stream->side(), contact, records(packed_b));
      }
      return contact;
    }
  }

  // After loop B and the join: the listed particles' loads applied (apply_contact_loads).
  void apply_contact_loads_beside(const contact::LoopContact& contact, double step_dt) {
    if constexpr (std::is_same_v<Real, double>)
      apply_contact_loads(backend, prm, fields(), records(packed_a), contact, external_fx.data(),
                          external_fy.data(), external_heat.data(), failure.data(), step_dt);
  }

  ParticleView<Real> view() const {
    auto& p = const_cast<ParticleArrays<Real>&>(particles);
    return {count,         p.id.data(),      p.x.data(),
            p.y.data(),    p.vx.data(),      p.vy.data(),
            p.mass.data(), p.density.data(), data_or_null(p.temperature),
            p.flags.data()};
  }

  // Replays from the last good state one step at a time to name the failing step, then leaves
  // the state at the step before it and throws.
  // The next step towards `target` (infinity: the stable step): equal steps that land on it,
  // none above the stable step (to 1e-6), rather than full steps and a short last one (a penalty
  // contact's kick grows as 1/dt); the stable step itself when it fits (to 1e-9), so that
  // fixed steps need no kick corrections. The replay of a failure takes the same steps.
  double step_toward(double target) const {
    const double remaining = target - time;
    if (!(remaining < 1e300)) return dt;
    const double count = std::max(1.0, std::ceil(remaining / dt - 1e-6));
    const double step_dt = remaining / count;
    return std::abs(step_dt - dt) <= 1e-9 * dt ? dt : step_dt;
  }

  [[noreturn]] void fail_from_snapshot(double step_dt_limit_time) {
    restore_snapshot();
    const std::int64_t replay_start = steps;
    for (;;) {
      take_snapshot();
      const double step_dt = step_toward(step_dt_limit_time);
      one_step(step_dt > 0 ? step_dt : dt, false);
      const unsigned long long code = read_failure();
      if (code != ~0ull) {
        const std::uint32_t index = std::uint32_t(code >> 8);
        const std::string message = particle_message(index, describe(unsigned(code & 0xff)));
        restore_snapshot();
        throw NumericalError(message + "; the state is left at the last good step " +
                             std::to_string(steps));
      }
      if (steps > replay_start + config.numerics.dt_interval + 1)
        throw InternalError("sph: a failure flagged on the device did not reproduce in replay");
    }
  }

  // The first neighbour list and the initial half kick v^{1/2} = v^0 + dt/2 a^0 (temperatures
  // do not advance).
  void start() {
    rebuild_neighbours();
    pack_state(backend, prm, fields(), records(packed_b), count);
    loops.velocities_and_temperatures(backend, prm, fields(), lists(), records(packed_b),
                                      records(packed_a), nullptr, nullptr, nullptr, nullptr,
                                      failure.data(), count, Real(0.5 * dt), Real(0), lanes);
    last_kick_dt = dt;  // v is ahead by half of this dt
    started = true;
    if (read_failure() != ~0ull)
      throw NumericalError("sph: the initial state gives non-finite forces");
    steps_until_check = std::max(1, checks_budget(0, initial_max_speed));
    take_snapshot();
  }

  // Steps until the next check: a particle at the largest speed (doubled for safety) must not
  // use up the rest of the half skin before then.
  int checks_budget(double used, double max_speed) const {
    if (!config.modules.mechanics || max_speed <= 0) return config.numerics.dt_interval;
    const double half_skin = 0.5 * config.numerics.skin_over_dx * config.dx;
    const double steps = (half_skin - used) / (2.0 * dt * max_speed);
    return int(std::clamp(std::floor(steps), 0.0, double(config.numerics.dt_interval)));
  }

  void check(double limit_time) {
    steps_since_check = 0;
    const CheckWords words = read_check_words(true);
    if (words.failure != ~0ull) fail_from_snapshot(limit_time);
    // Outrun since the last check: the loops have walked the full list since; fresh near lists.
    // (A refresh in between does not lower the flag: it is lowered here, where it is counted.)
    if (near_lists && words.near_stale != 0) {
      statistics.near_fallbacks += 1;
      refresh_near();
      lower_near_stale();
    }
    const double max_speed = std::sqrt(words.max_speed2);
    near_speed = max_speed;
    const double max_displacement = std::sqrt(words.max_displacement2);
    dt = stable_dt(max_speed);
    schedule(max_displacement, max_speed);
    take_snapshot();
  }

  // Rebuilds the list when less than half of what a fresh list allows is left, and sets the
  // steps until the next check.
  void schedule(double max_displacement, double max_speed) {
    const int fresh = std::max(1, checks_budget(0, max_speed));
    int left = checks_budget(max_displacement, max_speed);
    if (2 * left < fresh) {
      rebuild_neighbours();
      pack_state(backend, prm, fields(), records(packed_a), count);
      left = fresh;
    }
    steps_until_check = std::max(1, left);
  }
};

template <class Real>
Solver<Real>::Solver(const Config& config, const Backend& backend)
    : state_(std::make_unique<State>(config, backend)) {
  State& s = *state_;
  const Config& c = config;
  const Modules& m = c.modules;
  const HostParticles host = initial_particles(c);
  const std::size_t n = host.size();
  s.count = n;

  // Velocity groups: the last prescribing boundary whose region holds the particle.
  std::vector<std::uint8_t> group(n, 0);
  VelocityGroups<Real> groups;
  for (const Boundary& b : c.boundaries) {
    if (!b.prescribe_velocity) continue;
    if (groups.count == max_velocity_groups)
      throw InputError("sph: more than 16 velocity-prescribing [[sph.boundary]] tables");
    const int g = groups.count++;
    groups.v0[g][0] = Real(b.velocity[0]);
    groups.v0[g][1] = Real(b.velocity[1]);
    for (int k = 0; k < 4; ++k) groups.gradient[g][k] = Real(b.velocity_gradient[k]);
    for (std::size_t i = 0; i < n; ++i)
      if (b.region.contains(host.x[i], host.y[i])) group[i] = std::uint8_t(g);
  }

  ParticleArrays<Real>& p = s.particles;
  p.id = upload(backend, host.id);
  p.flags = upload(backend, host.flags);
  p.velocity_group = upload(backend, group);
  p.x = upload_as<Real>(backend, host.x);
  p.y = upload_as<Real>(backend, host.y);
  p.vx = upload_as<Real>(backend, host.vx);
  p.vy = upload_as<Real>(backend, host.vy);
  p.ax = DeviceArray<Real>(backend, n);
  p.ay = DeviceArray<Real>(backend, n);
  p.ax.set_zero();
  p.ay.set_zero();
  p.density = upload_as<Real>(backend, host.density);
  p.mass = upload_as<Real>(backend, host.mass);
  if (m.deviatoric_stress) {
    p.sxx = upload_as<Real>(backend, host.sxx);
    p.syy = upload_as<Real>(backend, host.syy);
    p.sxy = upload_as<Real>(backend, host.sxy);
    p.szz = upload_as<Real>(backend, host.szz);
  }
  if (m.plasticity) {
    p.plastic_strain = upload_as<Real>(backend, host.plastic_strain);
    p.plastic_work = upload_as<Real>(backend, host.plastic_work);
  }
  if (m.temperature()) p.temperature = upload_as<Real>(backend, host.temperature);
  p.x_ref = DeviceArray<Real>(backend, n);
  p.y_ref = DeviceArray<Real>(backend, n);
  for_each_array_pair(s.snapshot, p, [&](auto& a, auto& b) {
    a = std::remove_reference_t<decltype(a)>(backend, b.size());
  });
  s.packed_a = DeviceArray<Real>(backend, packed_fields * n);
  s.packed_b = DeviceArray<Real>(backend, packed_fields * n);
  s.speed2 = DeviceArray<Real>(backend, n);
  s.displacement2 = DeviceArray<Real>(backend, n);
  s.speed2.set_zero();
  s.displacement2.set_zero();
  s.failure = DeviceArray<unsigned long long>(backend, State::check_word_count);  // CheckWords
  s.clear_failure();

  Parameters<Real>& prm = s.prm;
  const double h = c.smoothing_length();
  prm.kernel = CubicSpline<Real>(Real(h));
  prm.h = Real(h);
  prm.support2 = Real(4 * h * h);
  prm.regulariser = Real(0.01 * h * h);
  prm.sound_speed = Real(c.material.sound_speed());
  prm.sound_speed2 = Real(c.material.sound_speed() * c.material.sound_speed());
  prm.rest_density = Real(c.material.density);
  prm.shear_modulus = Real(c.material.shear_modulus());
  prm.inverse_kernel_at_dx = Real(1) / CubicSpline<Real>(Real(h)).value(Real(c.dx));
  prm.as_epsilon = Real(c.artificial_stress_epsilon);
  prm.as_exponent = c.artificial_stress_exponent;
  prm.viscosity_alpha = Real(c.viscosity_alpha);
  prm.viscosity_beta = Real(c.viscosity_beta);
  prm.xsph_epsilon = Real(c.xsph_epsilon);
  prm.xsph_velocity_filter = Real(c.xsph_velocity_filter);
  prm.conductivity = Real(c.material.conductivity);
  prm.specific_heat = Real(c.material.specific_heat);
  prm.body_x = Real(c.body_force[0]);
  prm.body_y = Real(c.body_force[1]);
  prm.domain_min_x = Real(c.domain.min[0]);
  prm.domain_min_y = Real(c.domain.min[1]);
  prm.domain_max_x = Real(c.domain.max[0]);
  prm.domain_max_y = Real(c.domain.max[1]);
  prm.domain_is_error = !c.domain.remove_leaving;
  const double half_skin = 0.5 * c.numerics.skin_over_dx * c.dx;
  prm.half_skin2 = Real(half_skin * half_skin);
  prm.taylor_quinney = c.taylor_quinney;
  prm.jc = c.johnson_cook;
  prm.modules = m;
  prm.groups = groups;

  CellGrid<Real> grid;
  grid.cell = Real(2 * h + c.numerics.skin_over_dx * c.dx) * Real(1.0001);
  grid.min_x = Real(c.domain.min[0]);
  grid.min_y = Real(c.domain.min[1]);
  grid.nx = std::uint32_t(std::ceil((c.domain.max[0] - c.domain.min[0]) / double(grid.cell))) + 1;
  grid.ny = std::uint32_t(std::ceil((c.domain.max[1] - c.domain.min[1]) / double(grid.cell))) + 1;
  s.neighbours = std::make_unique<NeighbourList<Real>>(backend, grid);
  s.lanes = lanes_for(c.numerics.lanes_per_particle, n, backend);
  const LoopChoice loop = parse_loop_variant(c.numerics.loop_variant);
  s.loops = select_loops<Real>(loop, c.numerics.loop_variant);
  s.near_lists = loop.near;
  s.paired_records = loop.paired;
  s.near_margin = c.numerics.near_margin_over_skin * c.numerics.skin_over_dx * c.dx;
  prm.near_limit2 = Real(0.25 * s.near_margin * s.near_margin);
  if (loop.near) {
    s.near_end = DeviceArray<std::uint32_t>(backend, n);
    s.near_count = DeviceArray<std::uint32_t>(backend, n);
    s.x_near = DeviceArray<Real>(backend, n);
    s.y_near = DeviceArray<Real>(backend, n);
  }
  s.statistics.lanes_per_particle = s.lanes;

  double max_speed = 0;
  for (std::size_t i = 0; i < n; ++i)
    max_speed = std::max(max_speed, std::hypot(host.vx[i], host.vy[i]));
  s.dt = s.stable_dt(max_speed);
  s.initial_max_speed = max_speed;
  s.near_speed = max_speed;
  if (!(s.dt < 1e299))
    throw InputError("sph: no module limits the time step: set [sph.time] max_dt");
  std::ostringstream message;
  message.precision(4);
  message << "sph: " << n << " particles, dx = " << c.dx << " m, h = " << h
          << " m, c0 = " << c.material.sound_speed() << " m/s, dt = " << s.dt << " s, "
          << c.precision << " precision on " << backend.description();
  log_info(message.str());
}

template <class Real>
Solver<Real>::~Solver() = default;

template <class Real>
void Solver<Real>::step() {
  State& s = *state_;
  if (!s.started) s.start();
  const bool check_due = s.steps_since_check + 1 >= s.steps_until_check;
  s.one_step(s.dt, check_due);
  ++s.steps_since_check;
  if (check_due) s.check(std::numeric_limits<double>::infinity());
}

template <class Real>
void Solver<Real>::advance_to(double target) {
  State& s = *state_;
  std::int64_t guard = 0;
  while (s.time < target * (1 - 1e-14)) {
    if (!s.started) s.start();
    const double step_dt = s.step_toward(target);
    const bool last = s.time + step_dt >= target * (1 - 1e-12);
    // Decided before the step, so that loop A writes what the check reads.
    const bool check_due = s.steps_since_check + 1 >= s.steps_until_check || last;
    s.one_step(step_dt, check_due);
    if (last) s.time = target;  // exactly, so that the rounding of the sums does not drift
    ++s.steps_since_check;
    if (check_due) s.check(target);
    if (++guard > s.config.max_steps)
      throw NumericalError("sph: more than max_steps steps to reach t = " + std::to_string(target) +
                           " s");
  }
}

template <class Real>
double Solver<Real>::time() const {
  return state_->time;
}
template <class Real>
std::int64_t Solver<Real>::step_count() const {
  return state_->steps;
}
template <class Real>
double Solver<Real>::dt() const {
  return state_->dt;
}
template <class Real>
double Solver<Real>::last_max_speed() const {
  return state_->near_speed;
}
template <class Real>
std::size_t Solver<Real>::particle_count() const {
  return state_->count;
}
template <class Real>
const Config& Solver<Real>::config() const {
  return state_->config;
}
template <class Real>
const Backend& Solver<Real>::backend() const {
  return state_->backend;
}
template <class Real>
const SolverStatistics& Solver<Real>::statistics() const {
  return state_->statistics;
}
template <class Real>
ParticleView<Real> Solver<Real>::view() const {
  return state_->view();
}

template <class Real>
void Solver<Real>::set_external_load_hook(Hook hook) {
  State& s = *state_;
  if (hook && s.loop_contact.plan)
    throw InputError(
        "sph: a loop contact is set: clear it before setting an external load hook (one or the "
        "other)");
  s.hook = std::move(hook);
  if (s.hook) s.allocate_loads();
}

template <class Real>
void Solver<Real>::set_loop_contact(LoopContactHook contact) {
  State& s = *state_;
  if (contact.plan && !std::is_same_v<Real, double>)
    throw InputError(
        "sph: the loop contact (in the position loop or beside the force loop) needs double "
        "precision");
  if (bool(contact.plan) != bool(contact.finish))
    throw InternalError("sph: set_loop_contact takes both plan and finish, or neither");
  if (contact.plan && s.hook)
    throw InputError(
        "sph: an external load hook is set: clear it before setting a loop contact (one or the "
        "other)");
  s.loop_contact = std::move(contact);
  if (s.loop_contact.plan) s.allocate_loads();
  if (s.loop_contact.plan &&
      s.loop_contact.placement == LoopContactPlacement::beside_velocity_loop && !s.contact_stream)
    s.contact_stream = std::make_unique<StreamFork>(s.backend);
}

template <class Real>
std::size_t Solver<Real>::add_particle_array() {
  State& s = *state_;
  const std::size_t n = s.particles.x.size();
  for (auto* list : {&s.partner_arrays, &s.partner_scratch, &s.partner_snapshot}) {
    list->emplace_back(s.backend, n);
    list->back().set_zero();
  }
  return s.partner_arrays.size() - 1;
}

template <class Real>
Real* Solver<Real>::particle_array(std::size_t index) {
  State& s = *state_;
  if (index >= s.partner_arrays.size())
    throw InternalError("sph: no particle array " + std::to_string(index));
  return s.partner_arrays[index].data();
}

template <class Real>
HostParticles Solver<Real>::to_host() const {
  const State& s = *state_;
  const std::size_t n = s.count;
  const ParticleArrays<Real>& p = s.particles;
  HostParticles h;
  h.id = p.id.to_host();
  h.id.resize(n);
  h.flags = p.flags.to_host();
  h.flags.resize(n);
  h.x = download_as_double(p.x, n);
  h.y = download_as_double(p.y, n);
  h.vx = download_as_double(p.vx, n);
  h.vy = download_as_double(p.vy, n);
  const auto ax = download_as_double(p.ax, n), ay = download_as_double(p.ay, n);
  for (std::size_t i = 0; i < n; ++i) {  // velocities back to the time of the positions
    h.vx[i] -= 0.5 * s.last_kick_dt * ax[i];
    h.vy[i] -= 0.5 * s.last_kick_dt * ay[i];
  }
  h.density = download_as_double(p.density, n);
  h.mass = download_as_double(p.mass, n);
  h.sxx = download_as_double(p.sxx, n);
  h.syy = download_as_double(p.syy, n);
  h.sxy = download_as_double(p.sxy, n);
  h.szz = download_as_double(p.szz, n);
  h.plastic_strain = download_as_double(p.plastic_strain, n);
  h.plastic_work = download_as_double(p.plastic_work, n);
  h.temperature = download_as_double(p.temperature, n);
  if (p.temperature.empty()) h.temperature.assign(n, s.config.initial_temperature);
  h.plastic_strain_rate = download_as_double(s.plastic_strain_rate, n);
  const double c0 = s.config.material.sound_speed(), rho0 = s.config.material.density;
  h.pressure.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    h.pressure[i] = s.config.modules.mechanics ? c0 * c0 * (h.density[i] - rho0) : 0.0;
  return h;
}

template <class Real>
Energies Solver<Real>::energies() const {
  return state_->energies_of(0, state_->count);
}

template <class Real>
void Solver<Real>::record_plastic_strain_rate(bool on) {
  State& s = *state_;
  if (on && !s.config.modules.plasticity) return;  // no plasticity: the rate is zero
  if (on && s.plastic_strain_rate.empty()) {
    s.plastic_strain_rate = DeviceArray<Real>(s.backend, s.particles.x.size());
    s.plastic_strain_rate.set_zero();
  }
  s.record_rate = on;
}

double HostParticles::von_mises(std::size_t i) const {
  return std::sqrt(1.5 *
                   (sxx[i] * sxx[i] + syy[i] * syy[i] + szz[i] * szz[i] + 2 * sxy[i] * sxy[i]));
}

template class Solver<float>;
template class Solver<double>;

}  // namespace cosim::sph
