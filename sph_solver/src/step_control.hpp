// Step control and failure replay: the host's checks every few steps (the failure word, dt, the
// neighbour-list schedule), the snapshot of the last good state, and the replay that names a
// failing step and particle.
// Included once, by solver.cpp (the Solver<float> and Solver<double> instantiations).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "cosim/core/errors.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/units.hpp"
#include "particle_state.hpp"
#include "solver_state.hpp"

namespace cosim::sph {

template <class Real>
void Solver<Real>::State::take_snapshot() {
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
  step_start_saved = false;
}

// At the start of the first step after the snapshot: the range and the loop contact owner's
// state as the owner left them between the steps (the coupled run sets both after a window's
// last check), so that a replay from the snapshot starts where that step started.
template <class Real>
void Solver<Real>::State::save_step_start() {
  snapshot_range = temperature_range;
  if (loop_contact.save) loop_contact.save();
  step_start_saved = true;
}

template <class Real>
void Solver<Real>::State::restore_snapshot() {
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
  if (step_start_saved) {  // else no step since: the range and the owner's state are as then
    temperature_range = snapshot_range;
    apply_temperature_range();
    if (loop_contact.restore) loop_contact.restore();
  }
}

template <class Real>
void Solver<Real>::State::lower_near_stale() {
  const unsigned long long lowered = 0;
  copy_bytes(failure.data() + 1, memory_space(backend), &lowered, MemorySpace::host,
             sizeof(lowered), backend);
}

// with_maxima: reduce speed2 and displacement2 into words 2 and 3 first (the last step wrote
// them: one_step's before_check).
template <class Real>
typename Solver<Real>::State::CheckWords Solver<Real>::State::read_check_words(
    bool with_maxima) const {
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

// Replays from the last good state one step at a time to name the failing step, then leaves
// the state at the step before it and throws.
// The next step towards `target` (infinity: the stable step): equal steps that land on it,
// none above the stable step (to 1e-6), rather than full steps and a short last one (a penalty
// contact's kick grows as 1/dt); the stable step itself when it fits (to 1e-9), so that
// fixed steps need no kick corrections. The replay of a failure takes the same steps.
template <class Real>
double Solver<Real>::State::step_toward(double target) const {
  const double remaining = target - time;
  if (!(remaining < 1e300)) return dt;
  const double count = std::max(1.0, std::ceil(remaining / dt - 1e-6));
  const double step_dt = remaining / count;
  return std::abs(step_dt - dt) <= 1e-9 * dt ? dt : step_dt;
}

template <class Real>
void Solver<Real>::State::fail_from_snapshot(double step_dt_limit_time) {
  restore_snapshot();
  const std::int64_t replay_start = steps;
  for (;;) {
    take_snapshot();
    const double step_dt = step_toward(step_dt_limit_time);
    one_step(step_dt > 0 ? step_dt : dt, false);
    const unsigned long long code = read_failure();
    if (code != ~0ull) {
      const std::uint32_t index = std::uint32_t(code >> 8);
      const std::string message =
          particle_message(index, failure_text(index, unsigned(code & 0xff)));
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
template <class Real>
void Solver<Real>::State::start() {
  rebuild_neighbours();
  pack_state(backend, prm, fields(), records(packed_b), count);
  loops.force_loop(backend, prm, fields(), lists(), records(packed_b), records(packed_a), nullptr,
                   nullptr, nullptr, nullptr, failure.data(), count, Real(0.5 * dt), Real(0),
                   lanes);
  last_kick_dt = dt;  // v is ahead by half of this dt
  started = true;
  if (read_failure() != ~0ull)
    throw NumericalError("sph: the initial state gives non-finite forces");
  steps_until_check = std::max(1, checks_budget(0, initial_max_speed));
  take_snapshot();
}

// Steps until the next check: a particle at the largest speed (doubled for safety) must not
// use up the rest of the half skin before then.
template <class Real>
int Solver<Real>::State::checks_budget(double used, double max_speed) const {
  if (!config.modules.mechanics || max_speed <= 0) return config.numerics.dt_interval;
  const double half_skin = 0.5 * config.numerics.skin_over_dx * config.dx;
  const double steps = (half_skin - used) / (2.0 * dt * max_speed);
  return int(std::clamp(std::floor(steps), 0.0, double(config.numerics.dt_interval)));
}

template <class Real>
void Solver<Real>::State::check(double limit_time) {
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
template <class Real>
void Solver<Real>::State::schedule(double max_displacement, double max_speed) {
  const int fresh = std::max(1, checks_budget(0, max_speed));
  int left = checks_budget(max_displacement, max_speed);
  if (2 * left < fresh) {
    rebuild_neighbours();
    pack_state(backend, prm, fields(), records(packed_a), count);
    left = fresh;
  }
  steps_until_check = std::max(1, left);
}

template <class Real>
std::string Solver<Real>::State::particle_message(std::uint32_t index,
                                                  const std::string& what) const {
  std::uint32_t id = 0;
  Real x = 0, y = 0;
  copy_bytes(&id, MemorySpace::host, particles.id.data() + index, memory_space(backend), sizeof(id),
             backend);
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

template <class Real>
std::string Solver<Real>::State::failure_text(std::uint32_t index, unsigned code) const {
  if (code != temperature_out_of_range) return describe(code);
  Real t = 0;
  copy_bytes(&t, MemorySpace::host, particles.temperature.data() + index, memory_space(backend),
             sizeof(t), backend);
  const TemperatureRange& r = temperature_range;
  return "temperature " + with_unit(double(t), "K") + " is outside the range " +
         with_unit(r.lowest, "K") + " .. " + with_unit(r.highest, "K") +
         " of the temperatures that drive it (initial, held, the tool's" +
         (r.heated ? "; a heat source lifts the upper bound" : "; no heat source") +
         ") by more than " + with_unit(r.slack(), "K") +
         ": a numerical failure of the heat conduction's time integration (the maximum "
         "principle); is the step above the thermal bound (sph.time.thermal_safety)?";
}

template <class Real>
void Solver<Real>::State::apply_temperature_range() {
  const TemperatureRange& r = temperature_range;
  prm.temperature_floor = Real(r.floor(r.slack()));
  prm.temperature_ceiling = Real(r.ceiling(r.slack()));
}

}  // namespace cosim::sph
