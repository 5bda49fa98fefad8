// Writing probes.csv, energy.csv, .vtu/.pvd frames and summary.json of a tool run.
#include "cosim/fem/run_outputs.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "cosim/core/errors.hpp"
#include "cosim/io/output_folder.hpp"
#include "cosim/io/summary_json.hpp"

namespace cosim::fem {

nlohmann::json solver_settings(const FemConfig& config, const Backend& backend) {
  nlohmann::json settings;
  settings["side"] = config.reference ? "reference" : "fem_solver";
  settings["backend"] = to_string(backend.kind());
  settings["device_name"] = backend.device_name();
  settings["placement"] = io::placement_record(backend);
  settings["scheme"] = to_string(config.time.scheme);
  settings["mass"] = config.time.mass == MassMatrix::lumped ? "lumped" : "consistent";
  settings["solver"] =
      config.time.scheme == TimeScheme::forward_euler ? "none" : to_string(config.time.solver);
  settings["precision"] = "double";
  return settings;
}

namespace {

std::vector<io::Column> probe_columns(const ToolModel& model) {
  std::vector<io::Column> columns = {{"time", "s"}};
  for (const auto& probe : model.probes) columns.push_back({probe.name, "K"});
  columns.push_back({"peak_tool_temperature", "K"});
  return columns;
}
}  // namespace

RunOutputs::RunOutputs(const ToolModel& model, const std::string& out_dir, double initial_energy)
    : model_(model),
      folder_(io::make_output_folder(out_dir)),
      initial_energy_(initial_energy),
      probes_(folder_ + "/probes.csv", probe_columns(model)),
      energy_(folder_ + "/energy.csv", {{"time", "s"},
                                        {"heat_into_tool", "J/m"},
                                        {"friction_heat_to_tool", "J/m"},
                                        {"tool_internal_energy", "J/m"},
                                        {"tool_internal_energy_change", "J/m"},
                                        {"heat_through_other_faces", "J/m"},
                                        {"energy_balance_defect", "J/m"}}),
      series_(folder_ + "/tool.pvd"),
      other_faces_carry_heat_(!model.config.convection.empty() ||
                              std::any_of(model.system.dirichlet.begin(),
                                          model.system.dirichlet.end(),
                                          [](std::uint8_t fixed) { return fixed != 0; })) {}

void RunOutputs::record(const ThermalSolver& solver, const std::vector<double>& temperature,
                        double heat_into_tool, double friction_heat_to_tool) {
  std::vector<double> row = {solver.time()};
  for (const auto& probe : model_.probes) row.push_back(probe.value(temperature));
  row.push_back(*std::max_element(temperature.begin(), temperature.end()));
  probes_.write_row(row);
  const double energy = solver.internal_energy();
  const double change = energy - initial_energy_;
  // What the contact did not bring: through Dirichlet and convection faces, by difference; with
  // every other face insulated it is the books' defect (the linear solver's residual, round-off).
  const double rest = change - heat_into_tool;
  energy_.write_row({solver.time(), heat_into_tool, friction_heat_to_tool, energy, change,
                     other_faces_carry_heat_ ? rest : 0.0, other_faces_carry_heat_ ? 0.0 : rest});
  probes_.flush();
  energy_.flush();
}

void RunOutputs::frame(const ThermalSolver& solver, const std::vector<double>& temperature) {
  char name[32];
  std::snprintf(name, sizeof name, "tool_%05zu.vtu", frames_++);
  io::write_triangle_mesh_vtu(folder_ + "/" + name, model_.mesh.x, model_.mesh.y,
                              model_.mesh.triangles, {{"temperature", "K", 1, temperature}});
  series_.add(solver.time(), name);
}

void RunOutputs::last_good_frame(const std::vector<double>& temperature) {
  io::write_triangle_mesh_vtu(folder_ + "/tool_last_good.vtu", model_.mesh.x, model_.mesh.y,
                              model_.mesh.triangles, {{"temperature", "K", 1, temperature}});
  probes_.flush();
  energy_.flush();
}

void RunOutputs::write_summary(const nlohmann::json& extra) const {
  io::write_json_file(folder_ + "/summary.json", extra);
}

}  // namespace cosim::fem
