// Loop A, the position loop: velocity gradient, continuity, the Jaumann stress rate and the
// Johnson-Cook return, plastic heat, new positions; and the contact evaluated inside it.
// Included by the solver's own sources and by a loop contact's owner that compiles it with its
// contact (sph_solver/coupled/loop_contact.cpp).
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"
#include "cosim/core/forall_lanes.hpp"
#include "loop_inputs.hpp"
#include "neighbour_fetch.hpp"
#include "neighbour_lists.hpp"

namespace cosim::sph::detail {

// Loop A's contact: none (the plain kernel, which compiles no contact code), or the loop
// contact's (set_loop_contact): its owner's loop_contact overload for its own type, found by
// argument-dependent lookup where it instantiates the loop (sph_solver/coupled), evaluated for a
// listed particle at its new position with all lanes of its group.
struct NoLoopContact {};

template <class Real>
COSIM_HD inline void loop_contact(const NoLoopContact&, std::size_t, Real, Real, Real,
                                  const PackedParticle<Real>&, const Lanes&) {}

// Loop A: velocity gradient, continuity, stress and plasticity, positions. speed2 and
// displacement2 (set only for the step before a check, which reduces them; null otherwise): each
// particle's v^2 and squared displacement since the neighbour build. Contact: NoLoopContact or
// the owner's contact (loop_contact above).
template <class Variant, class Real, class Contact>
void position_loop(const Backend& backend, const Parameters<Real> prm, Fields<Real> f,
                   const NeighbourLists lists, const PackedRecords<Real> in,
                   const PackedRecords<Real> out, Real* speed2, Real* displacement2,
                   unsigned long long* failure, std::size_t n, Real dt, unsigned lanes_per_particle,
                   const Contact contact) {
  forall_lanes<neighbour_loop_min_blocks>(
      backend, n, lanes_per_particle,
      [=] COSIM_LAMBDA(std::size_t i, Lanes lanes) {
        const PackedParticle<Real> pi = in.load(i);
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
          for_each_neighbour<Variant::fetch>(in, lists.entries(full), lists.offsets[i],
                                             lists.end(i, full), lanes, pair);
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
          out.store(i,
                    make_packed(prm, x, y, vx, vy, pi.mass, density, sxx, syy, sxy, temperature));
          return EndOfStep{x, y, temperature};
        };
        EndOfStep end{};
        if (lanes.leader()) end = own_update();
        loop_contact(contact, i, end.x, end.y, end.temperature, pi, lanes);
      },
      neighbour_loop_serial_below);
}

}  // namespace cosim::sph::detail
