// The workpiece's side of each coupling window of a coupled run (coupling::WorkpieceWindows):
// a window's SPH steps and its message to the tool, the tool's answer taken, an answered window
// booked, guarded (the heat budget), recorded and reported; and the run's tally for summary.json.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "contact_driver.hpp"
#include "cosim/core/wall_clock.hpp"
#include "cosim/coupling/window_scheme.hpp"
#include "cosim/sph/particle_outputs.hpp"
#include "coupled_config.hpp"
#include "cut_record.hpp"

namespace cosim::sph::coupled {

// What the run counts across its windows (summary.json's figures, the energy books).
struct RunTally {
  Books books;
  std::int64_t windows_done = 0, windows_with_smaller_steps = 0;
  double solver_seconds = 0, exchange_seconds = 0;  // [s] in the SPH steps; waiting on the tool
  // The contact's near list (the particles its step visits), as of the last window.
  std::int64_t contact_list_builds = 0;
  double contact_listed_mean = 0;
  std::size_t contact_listed_largest = 0;
  // Set when a guard finds the state itself past the last good one (the heat budget): the state
  // written on failure is then the kept one.
  bool state_past_last_good = false;
};

// summary.json of the run (status "completed", or the failure's: io::record_failure has set it
// with its reason) from the header and partner fields already in `summary`.
void write_run_summary(nlohmann::json& summary, const std::string& status,
                       const Solver<double>& solver, const CoupledConfig& coupled,
                       const RunTally& tally, const CutRecord& record,
                       WallClock::time_point wall_start, const std::string& out_dir);

// Times at which something is due, every `interval` from `first` (interval 0: never but at the
// end).
struct Cadence {
  double interval = 0, next = 0;
  Cadence(double every, double first) : interval(every), next(first) {}
  bool due(double time) const { return interval > 0 && time >= next * (1 - 1e-12); }
  void passed(double time) {
    while (interval > 0 && next <= time * (1 + 1e-12)) next += interval;
  }
};

// What the windows work on: fixed for the run.
struct RunParts {
  const Config& config;
  const CoupledConfig& coupled;
  const Backend& backend;
  const coupling::InterfaceDefinition& definition;
  Solver<double>& solver;
  ContactDriver& driver;
  CutRecord& record;
  ParticleOutputs& particles;
  WallClock::time_point wall_start;
};

class RunWindows final : public coupling::WorkpieceWindows {
 public:
  // temperature_range: the maximum principle's driving temperatures so far (the tool's widen
  // it); initial: the particles at t = 0.
  RunWindows(const RunParts& parts, RunTally& tally, TemperatureRange& temperature_range,
             const HostParticles& initial);

  coupling::WorkpieceToTool advance(std::int64_t k) override;
  void take_result(std::int64_t k, const coupling::ToolToWorkpiece& result) override;
  void complete(std::int64_t k, double wait_s) override;

  // After the last window: the closing step that carries its defect into the particles.
  void close();
  // [K] per node: the tool's boundary temperatures last taken.
  const std::vector<double>& tool_temperature() const { return tool_temperature_; }

 private:
  // A window's message to the tool and the contact forces on the particles averaged over it.
  struct WindowOut {
    coupling::WorkpieceToTool loads;
    contact::ContactForces forces;
  };
  void book(std::int64_t k, double wait_s, const WindowOut& out,
            const std::vector<double>& temperatures_used);
  void guard_heat_budget(std::int64_t k);
  void write_outputs(std::int64_t k, double position_x);
  void report_progress_line(std::int64_t k, double position_x, double peak);

  const RunParts parts_;
  RunTally& tally_;
  TemperatureRange& temperature_range_;
  const CutGauge gauge_;
  double cutting_direction_[2];
  const Energies workpiece_initial_;
  const bool budget_on_;
  std::vector<double> tool_temperature_;
  Cadence frames_, probes_;
  WallClock::time_point last_progress_;
  // Each window's message and forces and the tool temperatures it was computed with, kept until
  // its answer is in (the parallel scheme answers one window late).
  std::map<std::int64_t, std::pair<WindowOut, std::vector<double>>> open_;
};

}  // namespace cosim::sph::coupled
