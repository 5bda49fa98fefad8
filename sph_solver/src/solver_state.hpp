// The SPH solver's state behind Solver<Real> (its pimpl): particle arrays, neighbour lists, step
// control, the contact seam; its methods live in the files named at each group below.
// Included by the solver's own sources only (sph_solver/src).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cosim/core/stream_fork.hpp"
#include "cosim/sph/neighbours.hpp"
#include "cosim/sph/solver.hpp"
#include "energies.hpp"
#include "loop_contact_kernels.hpp"
#include "loop_inputs.hpp"
#include "loop_kernels.hpp"
#include "neighbour_lists.hpp"

namespace cosim::sph {

using namespace detail;

template <class Real>
struct Solver<Real>::State {
  State(const Config& c, const Backend& b)
      : shared_config(share_config(c)), config(*shared_config), backend(b) {}
  std::shared_ptr<const Config> shared_config;
  const Config& config;
  Backend backend;
  Parameters<Real> prm;
  ParticleArrays<Real> particles, scratch, snapshot;
  // keep_state()'s copy (allocated at its first call), its count, time and kick.
  ParticleArrays<Real> kept;
  bool has_kept = false;
  std::size_t kept_count = 0;
  double kept_time = 0, kept_kick_dt = 0;
  TemperatureRange temperature_range;    // the maximum principle's guard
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
  LoopKernels<Real> loops{};  // the loops numerics.loop_variant names
  bool near_lists = false;
  // Near lists (numerics.near_lists): entries, ends, counts, positions at refresh.
  DeviceArray<std::uint32_t> near_list, near_end, near_count;
  DeviceArray<Real> x_near, y_near;
  double near_margin = 0;  // [m] near radius 2h + near_margin
  double near_travel = 0;  // [m] bound on any particle's displacement since the refresh
  double near_speed = 0;   // [m/s] the largest speed at the last check
  std::vector<DeviceArray<Real>> partner_arrays, partner_scratch, partner_snapshot;
  // Solver::bounded_heat's partner array (none until asked for) and whether the step under way
  // adds it (set when handed out, cleared by the step that adds it).
  static constexpr std::size_t no_array = ~std::size_t(0);
  std::size_t bounded_heat_array = no_array;
  bool bounded_heat_armed = false;
  Hook hook;
  LoopContactHook loop_contact;                         // plan and finish, or neither
  const LoopContactKernels* contact_kernels = nullptr;  // the loop contact's, for the variant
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
  // What the first step after the snapshot started with (save_step_start): the guard's range and
  // (LoopContactHook::save) the loop contact owner's state; false until that step.
  bool step_start_saved = false;
  TemperatureRange snapshot_range;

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
                                f.x,
                                f.y,
                                f.flags,
                                c.modules.mechanics && c.modules.body_force ? c.body_force[0] : 0.0,
                                c.modules.mechanics && c.modules.body_force ? c.body_force[1] : 0.0,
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
    return {storage.data(), storage.size() / packed_fields};
  }

  double stable_dt(double max_speed) const { return stable_time_step(config, max_speed); }

  // The words the host reads at each check, in one array so that one copy (one synchronisation)
  // reads them all: [0] the first failure (atomic minimum of index << 8 | code; ~0: none), [1] the
  // near lists' fallback flag (NeighbourLists::stale; 0: lowered), [2] and [3] the largest v^2 and
  // squared displacement of the last step (Real, reduced on the device just before the copy).
  static constexpr std::size_t check_word_count = 4;
  struct CheckWords {
    unsigned long long failure, near_stale;
    double max_speed2, max_displacement2;
  };

  unsigned long long read_failure() const { return read_check_words().failure; }

  // The neighbour search (neighbour_search.hpp): the sort, the Verlet list, the near lists.
  void rebuild_neighbours();
  void refresh_near();
  NeighbourLists lists() const;

  // Step control and failure replay (step_control.hpp): checks, snapshots, the replay.
  void take_snapshot();
  void restore_snapshot();
  void save_step_start();
  void clear_failure() {  // and lower the fallback flag (after a restore the lists are refreshed)
    const unsigned long long words[check_word_count] = {~0ull, 0ull, 0ull, 0ull};
    failure.copy_from_host(std::span<const unsigned long long>(words, check_word_count));
  }
  void lower_near_stale();
  CheckWords read_check_words(bool with_maxima = false) const;
  double step_toward(double target) const;
  [[noreturn]] void fail_from_snapshot(double step_dt_limit_time);
  void start();
  int checks_budget(double used, double max_speed) const;
  void check(double limit_time);
  void schedule(double max_displacement, double max_speed);
  std::string particle_message(std::uint32_t index, const std::string& what) const;
  // What a failure code says of particle `index` (the temperature and the bounds for the
  // maximum principle's).
  std::string failure_text(std::uint32_t index, unsigned code) const;
  // The guard's bounds into the loops' parameters.
  void apply_temperature_range();
  HostParticles host_of(const ParticleArrays<Real>& p, std::size_t n, double kick_dt,
                        bool with_rate) const;

  // The contact seam (contact_seam.hpp): the loads and the contact beside the force loop.
  void allocate_loads();
  void zero_loads();
  void finish_loop_contact();
  LoopContactStep start_contact_beside_loop_b(const ExternalLoads<Real>& load_arrays,
                                              double step_dt);
  void apply_contact_loads_beside(const LoopContactStep& contact, double step_dt);

  // The step itself (solver.cpp).
  // before_check: the step after which check() runs (loop A then writes speed2, displacement2).
  void one_step(double step_dt, bool before_check);

  ParticleView<Real> view() const {
    auto& p = const_cast<ParticleArrays<Real>&>(particles);
    return {count,         p.id.data(),      p.x.data(),
            p.y.data(),    p.vx.data(),      p.vy.data(),
            p.mass.data(), p.density.data(), data_or_null(p.temperature),
            p.flags.data()};
  }
};

}  // namespace cosim::sph
