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
// Here: the solver's construction, the step's sequence (one_step) and the public interface; the
// loops, the neighbour search, step control and the contact seam are in the files included below.
#include "cosim/sph/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "contact_seam.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/units.hpp"
#include "log.hpp"
#include "neighbour_search.hpp"
#include "particle_state.hpp"
#include "solver_state.hpp"
#include "step_control.hpp"

namespace cosim::sph {

const std::vector<std::string>& compiled_loop_variants() {
  static const std::vector<std::string> names = {"lean", "reference"};
  return names;
}

// before_check: the step after which check() runs (loop A then writes speed2, displacement2).
template <class Real>
void Solver<Real>::State::one_step(double step_dt, bool before_check) {
  if (!step_start_saved) save_step_start();
  const Real dt_real = Real(step_dt);
  if (config.modules.mechanics && step_dt != last_kick_dt)
    correct_kick(backend, fields(), records(packed_a), count, Real(0.5 * (step_dt - last_kick_dt)));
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
      loop_contact.plan && loop_contact.placement == LoopContactPlacement::beside_force_loop;
  if (loop_contact.plan && !beside) {
    if constexpr (std::is_same_v<Real, double>) {  // set_loop_contact refuses float
      const LoopContactStep contact =
          loop_contact.plan(view(), load_arrays, time + step_dt, step_dt);
      if (contact.order) contact.order(contact.pending);  // loop A rewrites what it reads
      contact_kernels->position_loop(backend, prm, fields(), lists(), records(packed_a),
                                     records(packed_b), check_speed2, check_displacement2,
                                     failure.data(), count, dt_real, lanes, contact.body);
    }
  } else
    loops.position_loop(backend, prm, fields(), lists(), records(packed_a), records(packed_b),
                        check_speed2, check_displacement2, failure.data(), count, dt_real, lanes,
                        NoLoopContact{});
  // Beside loop B: the plan now (the view as the hook's), the contact on the side stream.
  const LoopContactStep side_contact =
      beside ? start_contact_beside_loop_b(load_arrays, step_dt) : LoopContactStep{};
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
  loops.force_loop(backend, prm, fields(), lists(), records(packed_b), records(packed_a),
                   loads ? external_fx.data() : nullptr, loads ? external_fy.data() : nullptr,
                   loads ? external_heat.data() : nullptr, fused ? side_contact.listed : nullptr,
                   failure.data(), count, dt_real, dt_real, lanes);
  if (beside) {
    if (side_contact.active) contact_stream->join();
    finish_loop_contact();
    if (side_contact.active && !fused) apply_contact_loads_beside(side_contact, step_dt);
  }
  if (bounded_heat_armed) {
    add_bounded_heat(backend, fields(), records(packed_a),
                     partner_arrays[bounded_heat_array].data(), prm.specific_heat,
                     Real(temperature_range.floor()), Real(temperature_range.ceiling()),
                     failure.data(), count);
    bounded_heat_armed = false;
  }
  last_kick_dt = step_dt;
  time += step_dt;
  steps += 1;
}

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
  // The maximum principle's range: the initial temperatures (held particles' included).
  TemperatureRange& range = s.temperature_range;
  range.guarded = m.temperature() && n > 0;
  range.heated = m.plastic_heat;
  if (range.guarded) {
    const auto [coolest, hottest] =
        std::minmax_element(host.temperature.begin(), host.temperature.end());
    range.lowest = *coolest;
    range.highest = *hottest;
  }
  s.apply_temperature_range();

  CellGrid<Real> grid;
  grid.cell = Real(2 * h + c.numerics.skin_over_dx * c.dx) * Real(1.0001);
  grid.min_x = Real(c.domain.min[0]);
  grid.min_y = Real(c.domain.min[1]);
  grid.nx = std::uint32_t(std::ceil((c.domain.max[0] - c.domain.min[0]) / double(grid.cell))) + 1;
  grid.ny = std::uint32_t(std::ceil((c.domain.max[1] - c.domain.min[1]) / double(grid.cell))) + 1;
  s.neighbours = std::make_unique<NeighbourList<Real>>(backend, grid);
  s.lanes = lanes_for(c.numerics.lanes_per_particle, n, backend);
  s.loops = select_loops<Real>(c.numerics.loop_variant);
  s.near_lists = c.numerics.near_lists;
  s.near_margin = c.numerics.near_margin_over_skin * c.numerics.skin_over_dx * c.dx;
  prm.near_limit2 = Real(0.25 * s.near_margin * s.near_margin);
  if (s.near_lists) {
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
  log_info("sph: " + count_text(double(n)) + " particles, dx = " + with_unit(c.dx, "m") +
           ", h = " + with_unit(h, "m") + ", c0 = " + with_unit(c.material.sound_speed(), "m/s") +
           ", dt = " + with_unit(s.dt, "s") + ", " + c.precision + " precision on " +
           backend.description());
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
    throw_if_stop_requested("in an SPH step");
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
      throw NumericalError("sph: more than max_steps steps to reach t = " + with_unit(target, "s"));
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
  if (s.hook) {  // its heat is the hook's owner's to bound (set_temperature_range)
    s.temperature_range.guarded = false;
    s.apply_temperature_range();
  }
}

template <class Real>
void Solver<Real>::set_loop_contact(LoopContactHook contact) {
  State& s = *state_;
  if (contact.plan && !std::is_same_v<Real, double>)
    throw InputError(
        "sph: the loop contact (in the position loop or beside the force loop) needs double "
        "precision");
  if (bool(contact.plan) != bool(contact.finish) || bool(contact.save) != bool(contact.restore) ||
      (contact.save && !contact.plan))
    throw InternalError(
        "sph: set_loop_contact takes both plan and finish (and save and restore, or neither of "
        "those), or none");
  if (contact.plan && s.hook)
    throw InputError(
        "sph: an external load hook is set: clear it before setting a loop contact (one or the "
        "other)");
  if (contact.plan && !contact.kernels)
    throw InternalError("sph: set_loop_contact needs the owner's kernels with its plan");
  s.contact_kernels = contact.plan ? &contact.kernels(s.config.numerics.loop_variant) : nullptr;
  s.loop_contact = std::move(contact);
  if (s.loop_contact.plan) s.allocate_loads();
  if (s.loop_contact.plan) {  // as for a hook: the contact's owner sets the range
    s.temperature_range.guarded = false;
    s.apply_temperature_range();
  }
  if (s.loop_contact.plan && s.loop_contact.placement == LoopContactPlacement::beside_force_loop &&
      !s.contact_stream)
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
Real* Solver<Real>::bounded_heat() {
  State& s = *state_;
  if (s.bounded_heat_array == State::no_array) s.bounded_heat_array = add_particle_array();
  s.bounded_heat_armed = true;
  return s.partner_arrays[s.bounded_heat_array].data();
}

template <class Real>
double Solver<Real>::take_bounded_heat() {
  State& s = *state_;
  if (s.bounded_heat_array == State::no_array) return 0.0;
  DeviceArray<Real>& heat = s.partner_arrays[s.bounded_heat_array];
  const double taken = double(reduce_sum(s.backend, heat.data(), s.count));
  heat.set_zero();
  return taken;
}

template <class Real>
HostParticles Solver<Real>::to_host() const {
  const State& s = *state_;
  return s.host_of(s.particles, s.count, s.last_kick_dt, true);
}

template <class Real>
void Solver<Real>::keep_state() {
  State& s = *state_;
  if (!s.has_kept)
    for_each_array_pair(s.kept, s.particles, [&](auto& a, auto& b) {
      a = std::remove_reference_t<decltype(a)>(s.backend, b.size());
    });
  for_each_array_pair(s.kept, s.particles, [](auto& a, auto& b) { a.copy_from(b); });
  s.has_kept = true;
  s.kept_count = s.count;
  s.kept_time = s.time;
  s.kept_kick_dt = s.last_kick_dt;
}

template <class Real>
HostParticles Solver<Real>::kept_state() const {
  const State& s = *state_;
  if (!s.has_kept) throw InternalError("sph: kept_state() before keep_state()");
  return s.host_of(s.kept, s.kept_count, s.kept_kick_dt, false);
}

template <class Real>
double Solver<Real>::kept_time() const {
  return state_->kept_time;
}

template <class Real>
const TemperatureRange& Solver<Real>::temperature_range() const {
  return state_->temperature_range;
}

template <class Real>
void Solver<Real>::set_temperature_range(const TemperatureRange& range) {
  State& s = *state_;
  s.temperature_range = range;
  if (s.particles.temperature.empty()) s.temperature_range.guarded = false;
  s.apply_temperature_range();
}

// The state of arrays p (the particles or a kept copy) on the host, velocities at the positions'
// time (p's last kick was kick_dt).
template <class Real>
HostParticles Solver<Real>::State::host_of(const ParticleArrays<Real>& p, std::size_t n,
                                           double kick_dt, bool with_rate) const {
  const State& s = *this;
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
    h.vx[i] -= 0.5 * kick_dt * ax[i];
    h.vy[i] -= 0.5 * kick_dt * ay[i];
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
  if (with_rate) h.plastic_strain_rate = download_as_double(s.plastic_strain_rate, n);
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

double TemperatureRange::slack() const {
  const double magnitude = std::max(std::abs(lowest), std::abs(highest));
  return std::max({relative_slack * (highest - lowest), minimum_slack, rounding_slack * magnitude});
}

double TemperatureRange::floor(double margin) const {
  return guarded ? lowest - margin : -std::numeric_limits<double>::infinity();
}

double TemperatureRange::ceiling(double margin) const {
  return guarded && !heated ? highest + margin : std::numeric_limits<double>::infinity();
}

void TemperatureRange::widen(double low, double high) {
  if (!std::isnan(low)) lowest = std::min(lowest, low);
  if (!std::isnan(high)) highest = std::max(highest, high);
}

double HostParticles::von_mises(std::size_t i) const {
  return std::sqrt(1.5 *
                   (sxx[i] * sxx[i] + syy[i] * syy[i] + szz[i] * szz[i] + 2 * sxy[i] * sxy[i]));
}

template class Solver<float>;
template class Solver<double>;

}  // namespace cosim::sph
