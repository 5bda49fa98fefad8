// Loop B, the force loop: forces from the stress (with viscosity and artificial stress) and heat
// conduction, new velocities and temperatures; and the loads of a contact beside it.
// Included by the solver's own sources and by a loop contact's owner that compiles it with its
// contact (sph_solver/coupled/loop_contact.cpp).
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/forall_lanes.hpp"
#include "cosim/sph/loop_contact.hpp"
#include "loop_inputs.hpp"
#include "neighbour_fetch.hpp"
#include "neighbour_lists.hpp"

namespace cosim::sph::detail {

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
// acceleration and temperature checked (a NaN or an infinity fails the step, and so does a
// temperature beyond the maximum principle's bounds) and stored.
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
    if (!is_finite(next.temperature))
      record_failure(failure, i, temperature_not_finite);
    else if (next.temperature < prm.temperature_floor || next.temperature > prm.temperature_ceiling)
      record_failure(failure, i, temperature_out_of_range);
    f.temperature[i] = next.temperature;
  }
}

// Loop B's update of particle i by its group of lanes: forces and heat conduction over its
// neighbours, then its velocity and temperature with the external loads (arrays or null), stored
// in the state and in `out`. Loop B's body, and the contact beside it for the listed particles.
template <class Variant, class Real>
COSIM_HD inline void force_loop_update(const Parameters<Real>& prm, const Fields<Real>& f,
                                       const NeighbourLists& lists, const PackedRecords<Real>& in,
                                       const PackedRecords<Real>& out, Real* external_fx,
                                       Real* external_fy, Real* external_heat,
                                       unsigned long long* failure, std::size_t i, Real dt_velocity,
                                       Real dt_temperature, const Lanes& lanes) {
  const PackedParticle<Real> pi = in.load(i);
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
  for_each_neighbour<Variant::fetch>(in, lists.entries(full), lists.offsets[i], lists.end(i, full),
                                     lanes, pair);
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
  out.store(i, next);
}

// Loop B: forces and heat conduction; velocities and temperatures. skip (null: none): particles
// with skip[i] != 0 are left to the contact beside the loop (contact_and_force_loop_update).
template <class Variant, class Real>
void force_loop(const Backend& backend, const Parameters<Real> prm, Fields<Real> f,
                const NeighbourLists lists, const PackedRecords<Real> in,
                const PackedRecords<Real> out, Real* external_fx, Real* external_fy,
                Real* external_heat, const std::uint32_t* skip, unsigned long long* failure,
                std::size_t n, Real dt_velocity, Real dt_temperature, unsigned lanes_per_particle) {
  forall_lanes<neighbour_loop_min_blocks>(
      backend, n, lanes_per_particle,
      [=] COSIM_LAMBDA(std::size_t i, Lanes lanes) {
        if (skip && skip[i]) return;  // the same i on every lane of the group
        force_loop_update<Variant>(prm, f, lists, in, out, external_fx, external_fy, external_heat,
                                   failure, i, dt_velocity, dt_temperature, lanes);
      },
      neighbour_loop_serial_below);
}

// After loop B and the contact beside it: the loads of the listed particles added to their
// velocities, accelerations and temperatures as loop B adds a hook's (add_external_load: the
// same bits), in the state arrays and in the records loop B wrote; the loads zeroed.
inline void apply_contact_loads(const Backend& backend, const Parameters<double> prm,
                                Fields<double> f, const PackedRecords<double> records,
                                const LoopContactStep contact, double* load_x, double* load_y,
                                double* load_heat, unsigned long long* failure, double dt) {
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

}  // namespace cosim::sph::detail
