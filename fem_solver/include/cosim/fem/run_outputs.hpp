// The files a tool run writes (DESIGN.md output contract): probes.csv, energy.csv, tool_*.vtu
// frames with tool.pvd, and summary.json, into the run's output folder.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cosim/core/backend.hpp"
#include "cosim/fem/thermal_solver.hpp"
#include "cosim/fem/tool_model.hpp"
#include "cosim/io/csv_writer.hpp"
#include "cosim/io/vtk_writer.hpp"

namespace cosim::fem {

// The solver's settings for summary.json: which FEM side ("fem_solver" or "reference"), backend
// and card, scheme, capacity matrix, linear solver.
nlohmann::json solver_settings(const FemConfig& config, const Backend& backend);

class RunOutputs {
 public:
  // Creates `out_dir` (InputError when it cannot) and opens the CSV files.
  RunOutputs(const ToolModel& model, const std::string& out_dir, double initial_energy);
  // One row of probes.csv and energy.csv at the solver's time; heat totals since t = 0 [J/m].
  void record(const ThermalSolver& solver, const std::vector<double>& temperature,
              double heat_into_tool, double friction_heat_to_tool);
  // One .vtu frame of the tool temperature, added to tool.pvd.
  void frame(const ThermalSolver& solver, const std::vector<double>& temperature);
  // The last good state of a failed run: tool_last_good.vtu (the temperatures before the failing
  // window), and the CSV rows so far flushed.
  void last_good_frame(const std::vector<double>& temperature);
  // Writes summary.json: `extra` merged into the common fields.
  void write_summary(const nlohmann::json& extra) const;
  double initial_energy() const noexcept { return initial_energy_; }
  bool other_faces_carry_heat() const noexcept { return other_faces_carry_heat_; }
  const std::string& folder() const noexcept { return folder_; }

 private:
  const ToolModel& model_;
  std::string folder_;
  double initial_energy_;
  io::CsvWriter probes_, energy_;
  io::PvdSeries series_;
  // A Dirichlet node or a convection face: energy.csv's heat_through_other_faces is the stored
  // change minus the contact heat (the defect inside it); else that is the energy_balance_defect.
  bool other_faces_carry_heat_;
  std::size_t frames_ = 0;
};

}  // namespace cosim::fem
