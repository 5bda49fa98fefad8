// The SPH workpiece solver: 2D plane-strain updated-Lagrangian SPH (PHYSICS.md section 3) on one
// backend, in float or double, with a seam where the contact adds forces and heat per particle.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/loop_contact.hpp"
#include "cosim/sph/particles.hpp"

namespace cosim::sph {

// Read-only device pointers to the particle state (for the contact kernels), valid until the
// next step; positions at the current time, velocities half a step ahead.
template <class Real>
struct ParticleView {
  std::size_t count = 0;
  const std::uint32_t* id = nullptr;
  const Real *x = nullptr, *y = nullptr, *vx = nullptr, *vy = nullptr;
  const Real *mass = nullptr, *density = nullptr,
             *temperature = nullptr;    // temperature may be null
  const std::uint8_t* flags = nullptr;  // prescribed_velocity_flag | fixed_temperature_flag
};

// Per-particle loads the hook adds (device pointers, zeroed before each call): force [N/m] and
// heat [W/m], per unit depth.
template <class Real>
struct ExternalLoads {
  Real *force_x = nullptr, *force_y = nullptr, *heat = nullptr;
};

struct Energies {
  double kinetic = 0;       // [J/m]
  double elastic = 0;       // [J/m] sum V (S:S / (4G) + p^2 / (2K))
  double plastic_work = 0;  // [J/m]
  double thermal = 0;       // [J/m] sum m cp (T - T_ref)
  // [J/m] -sum m g . x over the particles the body force g accelerates (not those of a
  // prescribed velocity; 0 without [sph] body_force): its drop is the body force's work.
  double body_force_potential = 0;
};

struct SolverStatistics {
  std::int64_t neighbour_builds = 0;
  double neighbour_seconds = 0;     // host wall time in neighbour-list builds (device synced)
  std::size_t neighbour_pairs = 0;  // entries of the last list
  std::size_t removed_particles = 0;
  Energies removed_energy;  // [J/m] what the removed particles held when they left the domain
  unsigned lanes_per_particle = 1;  // GPU threads per particle in the neighbour loops
  std::size_t near_pairs = 0;       // entries of the near lists at the last build (near only)
  std::int64_t near_refreshes = 0;  // near-list refreshes (near only)
  // Checks that found a particle had outrun the near lists (the loops then walked the full
  // Verlet list until the refresh; near only).
  std::int64_t near_fallbacks = 0;
};

// The maximum principle as the solver's runtime guard (docs/stability.md, "The workpiece and the
// cut"): heat conduction (between particles, from held particles, from a tool at given
// temperatures) cannot take a temperature outside the range of the temperatures that drive it;
// with a heat source (plastic heat, friction) only the lower bound holds. The force loop checks
// every particle's new temperature at every step against the bounds widened by slack(); one
// beyond them fails the step like a non-finite value (NumericalError naming the step, the
// particle, its temperature and the bounds; the state left at the last good step).
struct TemperatureRange {
  // Slack beyond the range: a share of its spread, at least minimum_slack (and a few float
  // rounding steps of the temperatures themselves). The explicit Brookshaw update below the
  // thermal bound is a convex combination of the neighbours' temperatures, so only round-off
  // leaves the range; a step above the bound rings far beyond it (tests/stability).
  static constexpr double relative_slack = 0.05;
  static constexpr double minimum_slack = 1e-3;   // [K]
  static constexpr double rounding_slack = 1e-5;  // [1] of the largest |temperature|
  double lowest = 0, highest = 0;                 // [K] the driving temperatures
  bool heated = false;                            // a heat source: the upper bound does not hold
  bool guarded = false;  // false: not checked (sources the solver does not know)

  double slack() const;
  void widen(double low, double high);  // a NaN is ignored
  // [K] the lowest and highest temperature the range allows, `margin` beyond it: -infinity and
  // infinity where the bound does not hold (not guarded; the ceiling also when heated).
  double floor(double margin = 0) const;
  double ceiling(double margin = 0) const;
};

// The names of the compiled neighbour-loop variants (numerics.loop_variant): "lean" and
// "reference" (docs/sph.md, "Loop variants").
const std::vector<std::string>& compiled_loop_variants();

template <class Real>
class Solver {
 public:
  using Hook = std::function<void(const ParticleView<Real>&, const ExternalLoads<Real>&,
                                  double time, double dt)>;

  Solver(const Config& config, const Backend& backend);
  ~Solver();
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  // One leapfrog step. Throws NumericalError (step, particle id, field) with the state set back
  // to the last good step.
  void step();
  // Steps until time() reaches `time`: equal steps no longer than the stable one that land on it
  // (the stable step itself when it fits a whole number of times).
  void advance_to(double time);

  double time() const;
  std::int64_t step_count() const;
  double dt() const;              // the step size in use
  double last_max_speed() const;  // [m/s] the largest particle speed at the last check
  std::size_t particle_count() const;
  const Config& config() const;
  const Backend& backend() const;
  const SolverStatistics& statistics() const;

  HostParticles to_host() const;
  // A copy of the whole state on the device, kept for a failure found after the state has moved
  // on (the coupled run's energy guard: the state of the last window that passed it); the first
  // call allocates it. kept_state() is that state as to_host() gives it (no plastic strain rate);
  // InternalError before any keep_state().
  void keep_state();
  HostParticles kept_state() const;
  double kept_time() const;

  // The maximum-principle guard (TemperatureRange): at construction the range of the initial
  // and held temperatures, heated with plastic heat, guarded where there is a temperature field.
  // Setting an external load hook or a loop contact turns it off (their heat is not the
  // solver's to know): its owner sets the range again (the coupled run: the tool's temperatures,
  // friction heat, the heat it gives back). Between steps, or from a hook or the loop contact's
  // finish for the step under way and those after it (its force loop checks against it). A replay
  // of a failure starts with the range of the first step after the last good state and sets it
  // again where the steps set it.
  const TemperatureRange& temperature_range() const;
  void set_temperature_range(const TemperatureRange& range);

  // Summed on the backend (no copy of the state), at the positions' time.
  Energies energies() const;
  // While on, every step records each particle's plastic strain rate dEp/dt [1/s] (0 where the
  // step was elastic), which to_host() then returns; off by default (it costs a write per
  // particle and step). No plasticity: nothing is recorded (to_host gives zeros).
  void record_plastic_strain_rate(bool on);

  // The contact seam: called every step after the positions moved, before forces are summed.
  void set_external_load_hook(Hook hook);

  // The contact in the solver's own loops (double only; InputError for float), faster seams for
  // a contact than the hook, with the same results (docs/sph.md "The contact seam"). plan(view,
  // the loads, time at the step's end, dt) gives the step's LoopContactStep; the owner's kernels
  // (kernels(numerics.loop_variant): the loops compiled with its contact, e.g.
  // sph::coupled::loop_contact_hook) evaluate the contact for each listed particle at its new
  // position, adding to the loads; finish() runs once the contact is done and before its loads
  // are used (the ordered interface sums; a partner may change the loads there). Where:
  // - in_position_loop: plan before the position loop (view at the step's start); the position
  //   loop evaluates the contact; finish; the force loop applies the loads as the hook's.
  // - beside_force_loop: plan after the position loop (view as the hook's); the contact runs
  //   on a side stream beside the force loop (which it does not wait for); finish; then one small
  //   pass adds the listed particles' loads as the force loop would have. finish may change the
  //   loads of listed particles only (the others' are not applied). When the plan says its loads
  //   are final at the contact (LoopContactStep::loads_final: finish will not change them), the
  //   side stream's pass also does the listed particles' force-loop update with them (the force
  //   loop skips those particles), and there is no pass after the force loop.
  // Set either this or the hook, not both (InputError).
  // save and restore (optional, both or neither): the owner's own state that decides the loads
  // (the coupled run's heat still to give back), kept with the last good state so that a replay
  // of a failure takes the steps the first pass took. save: at the start of the first step after
  // each last good state (what the owner set between the steps is part of it); restore: when the
  // solver goes back to that state.
  enum class LoopContactPlacement { in_position_loop, beside_force_loop };
  struct LoopContactHook {
    std::function<LoopContactStep(const ParticleView<Real>&, const ExternalLoads<Real>&,
                                  double time, double dt)>
        plan;
    std::function<void()> finish;
    LoopContactPlacement placement = LoopContactPlacement::in_position_loop;
    std::function<void()> save, restore;
    // The owner's kernels for the named loop variant (InputError for one it has not compiled).
    std::function<const detail::LoopContactKernels&(const std::string& loop_variant)> kernels;
  };
  void set_loop_contact(LoopContactHook contact);
  ParticleView<Real> view() const;
  // Per-particle arrays of a partner (e.g. the contact's friction-force history), zeroed, kept in
  // the particles' order: reordered at every neighbour build, saved and restored with the state
  // on failure replay. The pointer changes at builds: fetch it in each hook call.
  std::size_t add_particle_array();
  Real* particle_array(std::size_t index);
  // Heat [J/m] per particle that its owner adds to the temperatures at the end of the step under
  // way (filled from the loop contact's finish or a hook), each particle's as far as the maximum
  // principle's range lets it (TemperatureRange's bounds, without slack; unbounded where it is
  // not guarded; a held temperature takes it whole): an energy correction that cannot break the
  // bound (the conservative coupling's return). bounded_heat(): the array, zeroed, in the
  // particles' order (fetch it in each call); take_bounded_heat(): the heat the particles took
  // since the last call [J/m] (one reduction; the array zeroed again).
  Real* bounded_heat();
  double take_bounded_heat();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

extern template class Solver<float>;
extern template class Solver<double>;

// Builds the initial particles of a config on the host (bodies on their lattices, boundaries
// applied); exposed for tests.
HostParticles initial_particles(const Config& config);

}  // namespace cosim::sph
