// The coupled run's per-window files and a cut's headline results (cut_record.hpp).
#include "cut_record.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

namespace cosim::sph::coupled {

namespace fs = std::filesystem;

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
}

InterfaceTemperatures interface_temperatures(const coupling::InterfaceDefinition& d,
                                             const coupling::WorkpieceToTool& w,
                                             const std::vector<double>& t) {
  double weight = 0, workpiece = 0, tool = 0;
  for (std::size_t s = 0; s < d.segment_count(); ++s) {
    const double ta = t[d.segment_nodes[2 * s]], tb = t[d.segment_nodes[2 * s + 1]];
    // (phi_a + phi_b)^2 = 1: the contact matrix's aa + 2 ab + bb sums the pairs' conductances.
    weight += w.contact_matrix_aa[s] + 2 * w.contact_matrix_ab[s] + w.contact_matrix_bb[s];
    workpiece += w.weighted_temperature_a[s] + w.weighted_temperature_b[s];
    tool += w.contact_matrix_aa[s] * ta + w.contact_matrix_ab[s] * (ta + tb) +
            w.contact_matrix_bb[s] * tb;
  }
  if (!(weight > 0)) return {nan, nan, nan};
  return {workpiece / weight, tool / weight, (workpiece - tool) / weight};
}

CutGauge::CutGauge(const coupling::InterfaceDefinition& d, const HostParticles& initial) {
  double left = std::numeric_limits<double>::infinity(), top = -left;
  for (std::size_t i = 0; i < initial.size(); ++i) {
    left = std::min(left, initial.x[i]);
    top = std::max(top, initial.y[i]);
  }
  // The tool's foremost node between its lowest point and the workpiece's top (tool frame).
  double lowest = std::numeric_limits<double>::infinity();
  for (double y : d.node_y) lowest = std::min(lowest, y);
  const double band_top = std::max(top - d.initial_position[1], lowest);
  double foremost = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < d.node_count(); ++k)
    if (d.node_y[k] <= band_top) foremost = std::max(foremost, d.node_x[k]);
  reach_ = foremost - left;
}

CutRecord::CutRecord(const std::string& out_dir, double taylor_quinney,
                     const std::optional<coupling::CuttingPlan>& plan)
    : taylor_quinney_(taylor_quinney),
      plan_(plan),
      forces_((fs::path(out_dir) / "forces.csv").string(), {{"window", "1"},
                                                            {"time", "s"},
                                                            {"tool_position_x", "m"},
                                                            {"cut_length", "m"},
                                                            {"force_on_tool_x", "N/m"},
                                                            {"force_on_tool_y", "N/m"},
                                                            {"cutting_force", "N/m"},
                                                            {"passive_force", "N/m"}}),
      energy_((fs::path(out_dir) / "energy.csv").string(), {{"time", "s"},
                                                            {"tool_work", "J/m"},
                                                            {"heat_made", "J/m"},
                                                            {"plastic_work", "J/m"},
                                                            {"friction_heat", "J/m"},
                                                            {"workpiece_heat", "J/m"},
                                                            {"tool_heat", "J/m"},
                                                            {"tool_dirichlet_loss", "J/m"},
                                                            {"kinetic", "J/m"},
                                                            {"elastic", "J/m"},
                                                            {"stored_plastic_work", "J/m"},
                                                            {"removed", "J/m"},
                                                            {"balance_residual", "J/m"},
                                                            {"heat_out_of_workpiece", "J/m"},
                                                            {"friction_heat_to_tool", "J/m"},
                                                            {"heat_into_tool", "J/m"},
                                                            {"heat_returned_to_workpiece", "J/m"},
                                                            {"book_difference", "J/m"}}),
      windows_((fs::path(out_dir) / "windows.csv").string(),
               {{"window", "1"},
                {"time", "s"},
                {"exchange_wait", "s"},
                {"interface_workpiece_temperature", "K"},
                {"interface_tool_temperature", "K"},
                {"interface_temperature_gap", "K"},
                {"tool_boundary_temperature_max", "K"},
                {"tool_boundary_temperature_min", "K"},
                {"workpiece_temperature_min", "K"},
                {"workpiece_temperature_max", "K"}}) {
  if (plan_)
    chip_.emplace((fs::path(out_dir) / "chip.csv").string(),
                  std::vector<io::Column>{{"time", "s"},
                                          {"cut_length", "m"},
                                          {"chip_thickness_max", "m"},
                                          {"chip_thickness_min", "m"},
                                          {"chip_thickness_mean", "m"},
                                          {"chip_length", "m"},
                                          {"chip_particles", "1"},
                                          {"shear_angle_from_thickness", "deg"},
                                          {"shear_angle_from_strain_rate", "deg"}});
}

void CutRecord::chip(double time, double cut_length, const HostParticles& p,
                     const std::array<double, 2>& tool_position) {
  if (!plan_) return;
  cutting::ChipInput in;
  in.x = p.x;
  in.y = p.y;
  if (!p.plastic_strain_rate.empty() && p.plastic_strain_rate.size() == p.size())
    in.plastic_strain_rate = p.plastic_strain_rate;
  in.dx = plan_->spacing;
  in.surface_y = plan_->workpiece_height;
  in.uncut_chip_thickness = plan_->uncut_chip_thickness;
  in.rake_point = {tool_position[0] + plan_->rake_point[0],
                   tool_position[1] + plan_->rake_point[1]};
  in.rake_angle = plan_->rake_angle;
  // Keep the secondary shear zone on the rake face out of the primary zone's fit.
  in.options.strain_rate_rake_clearance = 2 * plan_->spacing;
  last_chip_ = cutting::measure_chip(in);
  last_chip_cut_length_ = cut_length;
  const double degree = 180 / 3.14159265358979323846;
  chip_->write_row({time, cut_length, last_chip_.thickness_max, last_chip_.thickness_min,
                    last_chip_.thickness_mean, last_chip_.chip_length,
                    double(last_chip_.chip_particles),
                    last_chip_.shear_angle_from_thickness * degree,
                    last_chip_.shear_angle_from_strain_rate * degree});
  chip_->flush();
}

void CutRecord::write_chip_profile(const std::string& out_dir) const {
  if (!plan_) return;
  io::CsvWriter profile((fs::path(out_dir) / "chip_profile.csv").string(),
                        {{"position_along_chip", "m"},
                         {"thickness", "m"},
                         {"thickness_raw", "m"},
                         {"outer_x", "m"},
                         {"outer_y", "m"},
                         {"inner_x", "m"},
                         {"inner_y", "m"},
                         {"formed", "1"}});
  for (const cutting::ThicknessSample& s : last_chip_.profile)
    profile.write_row({s.position, s.thickness, s.thickness_raw, s.outer_point.x, s.outer_point.y,
                       s.inner_point.x, s.inner_point.y, s.formed ? 1.0 : 0.0});
  profile.flush();
}

namespace {

// The balance of the tool's (and the body force's) work [J/m]: what it went into, and what is left
// unaccounted for
// (numerical dissipation: artificial viscosity, the penalty; heat into held particles).
struct Balance {
  double plastic_work, heat_made, workpiece_heat, tool_heat, kinetic, elastic, stored, removed,
      residual;
};
Balance balance_of(const Books& b, double taylor_quinney) {
  Balance r;
  r.plastic_work = b.workpiece.plastic_work + b.removed.plastic_work;
  r.heat_made = taylor_quinney * r.plastic_work + b.friction_heat;
  r.workpiece_heat = b.workpiece.thermal + b.removed.thermal;
  r.tool_heat = b.interface.tool_change + b.interface.tool_dirichlet_loss;
  r.kinetic = b.workpiece.kinetic + b.removed.kinetic;
  r.elastic = b.workpiece.elastic + b.removed.elastic;
  r.stored = (1 - taylor_quinney) * r.plastic_work;
  r.removed = b.removed.kinetic + b.removed.elastic + b.removed.thermal;
  r.residual = b.tool_work + b.body_force_work -
               (r.workpiece_heat + r.tool_heat + r.kinetic + r.elastic + r.stored);
  return r;
}

}  // namespace

double HeatBudget::allowed() const {
  return energy_in + std::max(relative_slack * std::abs(energy_in), minimum_slack);
}

HeatBudget heat_budget(const Books& books, double taylor_quinney) {
  HeatBudget budget;
  budget.tool_work = books.tool_work;
  budget.body_force_work = books.body_force_work;
  budget.initial_mechanical = books.initial_mechanical;
  budget.energy_in = books.tool_work + books.body_force_work + books.initial_mechanical;
  budget.heat_made = balance_of(books, taylor_quinney).heat_made;
  return budget;
}

bool budget_applies(const Config& config) {
  for (const Boundary& b : config.boundaries) {
    if (!b.prescribe_velocity) continue;
    const bool moves = b.velocity[0] != 0 || b.velocity[1] != 0;
    const bool deforms = b.velocity_gradient[0] != 0 || b.velocity_gradient[1] != 0 ||
                         b.velocity_gradient[2] != 0 || b.velocity_gradient[3] != 0;
    if (moves || deforms) return false;
  }
  return true;
}

void CutRecord::window(std::int64_t k, double time, double cut_length, double tool_position_x,
                       const contact::ContactForces& f, const double cutting_direction[2],
                       const Books& b, double wait, const InterfaceTemperatures& interface,
                       double tool_peak, double tool_min, double workpiece_min,
                       double workpiece_max) {
  last_ = contact::cutting_forces(f, cutting_direction);
  tool_peak_ = std::max(tool_peak_, tool_peak);
  forces_.write_row({double(k), time, tool_position_x, cut_length, -(f.normal_x + f.friction_x),
                     -(f.normal_y + f.friction_y), last_.cutting, last_.passive});
  const Balance r = balance_of(b, taylor_quinney_);
  energy_.write_row({time, b.tool_work, r.heat_made, r.plastic_work, b.friction_heat,
                     r.workpiece_heat, r.tool_heat, b.interface.tool_dirichlet_loss, r.kinetic,
                     r.elastic, r.stored, r.removed, r.residual, b.interface.heat_out_of_workpiece,
                     b.interface.friction_heat_to_tool, b.interface.heat_into_tool,
                     b.interface.heat_returned, b.interface.book_difference()});
  windows_.write_row({double(k), time, wait, interface.workpiece, interface.tool, interface.gap,
                      tool_peak, tool_min, workpiece_min, workpiece_max});
  rows_.push_back({cut_length, last_.cutting, last_.passive, interface.gap});
}

void CutRecord::flush() {
  forces_.flush();
  energy_.flush();
  windows_.flush();
}

contact::CuttingForces CutRecord::steady_forces() const {
  if (rows_.empty()) return {nan, nan};
  const double end = rows_.back().cut_length;
  double cutting = 0, passive = 0;
  std::size_t n = 0;
  for (const Row& row : rows_)
    if (row.cut_length >= 0.5 * end) cutting += row.cutting, passive += row.passive, ++n;
  if (n == 0 || !(end > 0)) return {nan, nan};
  return {cutting / double(n), passive / double(n)};
}

void CutRecord::write_rake_face(const std::string& out_dir, const coupling::InterfaceDefinition& d,
                                const std::vector<double>& t) const {
  if (!plan_) return;
  // The rake face: the line from the edge point (the tool frame's origin) along (-sin g, cos g),
  // from where the edge's rounding meets it.
  const double ux = -std::sin(plan_->rake_angle), uy = std::cos(plan_->rake_angle);
  const double start = plan_->rake_point[0] * ux + plan_->rake_point[1] * uy;
  struct Node {
    double distance, temperature;
  };
  std::vector<Node> nodes;
  for (std::size_t k = 0; k < d.node_count(); ++k) {
    const double along = d.node_x[k] * ux + d.node_y[k] * uy;
    const double off = d.node_x[k] * uy - d.node_y[k] * ux;
    if (std::abs(off) <= 1e-3 * plan_->spacing && along >= start * (1 - 1e-9))
      nodes.push_back({along, t[k]});
  }
  std::sort(nodes.begin(), nodes.end(),
            [](const Node& a, const Node& b) { return a.distance < b.distance; });
  io::CsvWriter file((fs::path(out_dir) / "rake_face.csv").string(),
                     {{"distance_from_edge_point", "m"}, {"tool_temperature", "K"}});
  for (const Node& n : nodes) file.write_row({n.distance, n.temperature});
  file.flush();
}

nlohmann::json CutRecord::results(const Books& b) const {
  nlohmann::json out;
  const Balance r = balance_of(b, taylor_quinney_);
  out["energy_balance"] = {
      {"tool_work_J_per_m", b.tool_work},
      {"body_force_work_J_per_m", b.body_force_work},
      {"initial_kinetic_and_elastic_J_per_m", b.initial_mechanical},
      {"heat_made_J_per_m", r.heat_made},
      {"heat_made_over_tool_work", b.tool_work > 0 ? r.heat_made / b.tool_work : nan},
      {"plastic_work_J_per_m", r.plastic_work},
      {"friction_heat_J_per_m", b.friction_heat},
      {"workpiece_heat_J_per_m", r.workpiece_heat},
      {"tool_heat_J_per_m", r.tool_heat},
      {"tool_dirichlet_loss_J_per_m", b.interface.tool_dirichlet_loss},
      {"kinetic_J_per_m", r.kinetic},
      {"elastic_J_per_m", r.elastic},
      {"stored_plastic_work_J_per_m", r.stored},
      {"removed_particles_energy_J_per_m", r.removed},
      {"residual_J_per_m", r.residual},
      {"residual_over_tool_work", b.tool_work > 0 ? r.residual / b.tool_work : nan}};
  out["tool_peak_temperature_K"] = tool_peak_;
  if (!plan_) return out;
  const contact::CuttingForces steady = steady_forces();
  double gap = 0;
  std::size_t n = 0;
  const double end = rows_.empty() ? 0.0 : rows_.back().cut_length;
  for (const Row& row : rows_)
    if (row.cut_length >= 0.5 * end && std::isfinite(row.gap)) gap += row.gap, ++n;
  out["cut_length_m"] = end;
  out["steady_part"] = "cut length from half the final cut length to its end";
  out["cutting_force_N_per_mm"] = steady.cutting * 1e-3;
  out["passive_force_N_per_mm"] = steady.passive * 1e-3;
  out["interface_temperature_gap_K"] = n ? gap / double(n) : nan;
  const cutting::ChipMeasure& c = last_chip_;
  const double degree = 180 / 3.14159265358979323846;
  out["chip"] = {{"measured_at_cut_length_m", last_chip_cut_length_},
                 {"valid", c.valid},
                 {"reason", c.reason},
                 {"thickness_max_um", c.thickness_max * 1e6},
                 {"thickness_min_um", c.thickness_min * 1e6},
                 {"thickness_mean_um", c.thickness_mean * 1e6},
                 {"chip_length_um", c.chip_length * 1e6},
                 {"compression_ratio", c.compression_ratio},
                 {"shear_angle_from_thickness_deg", c.shear_angle_from_thickness * degree},
                 {"shear_angle_from_strain_rate_deg", c.shear_angle_from_strain_rate * degree},
                 {"strain_rate_reason", c.strain_rate_reason},
                 {"rule",
                  "docs/cutting_measures.md: the chip at the last frame, measured from "
                  "its free surface"}};
  return out;
}

}  // namespace cosim::sph::coupled
