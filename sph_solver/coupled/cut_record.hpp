// What the coupled run writes per window and at its end (docs/cutting.md): forces.csv (the
// forces on the tool over the cut length), energy.csv (both bodies' energy books and the balance
// of the tool's work), windows.csv (exchange wait, interface temperatures), and the headline
// results of a cut for summary.json (Fc and Fp over the steady part, peak tool temperature,
// the interface temperature gap, the energy balance).
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cosim/contact/contact_forces.hpp"
#include "cosim/coupling/cutting_scene.hpp"
#include "cosim/coupling/interface_books.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/cutting/chip_geometry.hpp"
#include "cosim/io/csv_writer.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/solver.hpp"

namespace cosim::sph::coupled {

// The window's interface temperatures from its data (conductance-weighted over the pairs):
// the workpiece's and the tool's at the contact and their gap [K]; NaN without thermal contact.
struct InterfaceTemperatures {
  double workpiece = 0, tool = 0, gap = 0;
};
InterfaceTemperatures interface_temperatures(const coupling::InterfaceDefinition& d,
                                             const coupling::WorkpieceToTool& window,
                                             const std::vector<double>& tool_temperature);

// Where the tool stands against the workpiece: the cut length [m] (how far its foremost point
// at the workpiece's depth has passed the workpiece's left face; negative before contact).
class CutGauge {
 public:
  CutGauge(const coupling::InterfaceDefinition& d, const HostParticles& initial);
  double cut_length(double tool_position_x) const { return tool_position_x + reach_; }

 private:
  double reach_ = 0;  // foremost x of the tool (tool frame) less the workpiece's left face
};

// The energy books of a window [J/m], cumulative from t = 0.
struct Books {
  double tool_work = 0;                // int F . v_tool dt, the work of the tool on the particles
  double body_force_work = 0;          // sum m g . (x - x0) (Energies::body_force_potential)
  double initial_mechanical = 0;       // the particles' kinetic + elastic energy at t = 0
  double friction_heat = 0;            // eta |f . v_s| dt, both shares
  coupling::InterfaceBooks interface;  // heat across the interface, both sides' books
  Energies workpiece;  // now, less at t = 0 (thermal, kinetic, elastic), plastic work
  Energies removed;    // what the removed particles took
};

// The first law as the coupled run's runtime guard (docs/stability.md): the heat made (chi W_p +
// Q_fri, the books' sources) cannot exceed the mechanical energy put in: the tool's work, the
// body force's work and the kinetic and elastic energy the particles start with (a held particle
// gives heat, never work). The work of a prescribed velocity has no book: a scene that moves one
// is not checked (budget_applies). Slack: a share of the energy put in, at least minimum_slack
// (none put in, no heat: the bodies at rest).
struct HeatBudget {
  static constexpr double relative_slack = 0.05;
  static constexpr double minimum_slack = 1e-12;                      // [J/m]
  double energy_in = 0, heat_made = 0;                                // [J/m] cumulative
  double tool_work = 0, body_force_work = 0, initial_mechanical = 0;  // [J/m] energy_in's parts
  double allowed() const;  // [J/m] the most heat made the energy put in allows
  bool exceeded() const { return !(heat_made <= allowed()); }  // NaN: exceeded
};
HeatBudget heat_budget(const Books& books, double taylor_quinney);
// Whether the books hold every energy the scene puts in: not where a prescribed velocity
// ([[sph.boundary]] velocity_kind = "prescribed") is nonzero (its work is not booked).
bool budget_applies(const Config& config);

class CutRecord {
 public:
  // Opens forces.csv, energy.csv and windows.csv in out_dir.
  CutRecord(const std::string& out_dir, double taylor_quinney,
            const std::optional<coupling::CuttingPlan>& plan);

  // One window's rows. `forces`: the contact forces on the particles averaged over the window.
  void window(std::int64_t k, double time, double cut_length, double tool_position_x,
              const contact::ContactForces& forces, const double cutting_direction[2],
              const Books& books, double exchange_wait, const InterfaceTemperatures& interface,
              double tool_peak, double tool_min, double workpiece_min, double workpiece_max);
  void flush();

  // A cut's chip at `time` (a frame): one row of chip.csv (thickness max, min, mean, the shear
  // angles); kept as the last measure for the results. Nothing without a cutting plan.
  void chip(double time, double cut_length, const HostParticles& p,
            const std::array<double, 2>& tool_position);
  // chip_profile.csv of the last measure: the free surface's thickness along the chip.
  void write_chip_profile(const std::string& out_dir) const;
  // rake_face.csv: the tool's boundary temperatures on its rake face against the distance from
  // the edge point along it (a cut's rake angle; other scenes: nothing).
  void write_rake_face(const std::string& out_dir, const coupling::InterfaceDefinition& d,
                       const std::vector<double>& tool_temperature) const;

  // The last window's forces [N/m] and the running peak tool temperature [K].
  contact::CuttingForces last_forces() const { return last_; }
  double tool_peak() const { return tool_peak_; }

  // The headline results: Fc and Fp over the steady part of a cut (the second half of its cut
  // length; docs/cutting.md), the peak tool temperature, the energy balance, the mean interface
  // temperature gap over the steady part.
  nlohmann::json results(const Books& books) const;
  // The steady part's mean forces [N/m] (NaN before any window of it).
  contact::CuttingForces steady_forces() const;

 private:
  struct Row {
    double cut_length, cutting, passive, gap;
  };
  double taylor_quinney_;
  std::optional<coupling::CuttingPlan> plan_;
  io::CsvWriter forces_, energy_, windows_;
  std::optional<io::CsvWriter> chip_;
  cutting::ChipMeasure last_chip_;
  double last_chip_cut_length_ = 0;
  std::vector<Row> rows_;
  contact::CuttingForces last_;
  double tool_peak_ = 0;
};

}  // namespace cosim::sph::coupled
