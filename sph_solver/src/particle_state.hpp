// Kernels over the whole particle state: packing the records, permuting after a sort, the
// snapshot copy, the kick correction, the bounded heat, and moving arrays between host and backend.
// Included by the solver's own sources only (sph_solver/src).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/forall.hpp"
#include "loop_inputs.hpp"

namespace cosim::sph::detail {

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

// The bounded heat (Solver::bounded_heat): heat[i] [J/m] added to particle i's temperature after
// the step, as far as [lowest, highest] [K] lets it (a particle already beyond a bound is not moved
// further); a held temperature takes its heat whole and does not move. heat[i] becomes what the
// particle took; the temperature goes into the state array and the record the next loop reads.
// After a failure flagged in the step (failure[0] set), nothing is added: the step is replayed,
// and its failure names the temperature the loops made.
template <class Real>
void add_bounded_heat(const Backend& backend, Fields<Real> f, const PackedRecords<Real> records,
                      Real* heat, Real specific_heat, Real lowest, Real highest,
                      const unsigned long long* failure, std::size_t n) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    const Real q = heat[i];
    if (q == Real(0) || failure[0] != ~0ull) return;
    if (!f.temperature || (f.flags[i] & fixed_temperature_flag)) return;  // taken whole
    const Real capacity = f.mass[i] * specific_heat;                      // [J/(m K)]
    const Real t = f.temperature[i];
    const Real wanted = t + q / capacity;
    const Real next = q > Real(0) ? (wanted > highest ? (t > highest ? t : highest) : wanted)
                                  : (wanted < lowest ? (t < lowest ? t : lowest) : wanted);
    heat[i] = (next - t) * capacity;
    f.temperature[i] = next;
    PackedParticle<Real> record = records.load(i);
    record.temperature = next;
    records.store(i, record);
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

}  // namespace cosim::sph::detail
