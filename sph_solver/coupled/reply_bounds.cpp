// The workpiece's bounds on the tool partner's replies (reply_bounds.hpp): the scene's hottest
// temperature, the heat a window's loads allow, the tool's largest internal energy.
#include "reply_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/coupling/protocol_errors.hpp"

namespace cosim::sph::coupled {

namespace {

// [1] the margin over the highest temperature the scene can make: heat conduction cannot exceed
// it (the maximum principle); a heat source could only past the workpiece's melting, where the
// Johnson-Cook flow stress, and so the plastic and friction heat, vanish.
constexpr double margin = 2.0;
constexpr double relative_slack = 1e-6;  // [1] round-off of the heat bound

}  // namespace

ReplyBounds read_reply_bounds(const SceneSection& root, const Config& sph) {
  ReplyBounds b;
  // The highest temperature the scene states, and which key states it.
  double highest = sph.initial_temperature;
  std::string why = "sph.reference_temperature";
  auto consider = [&](double t, const std::string& key) {
    if (t > highest) highest = t, why = key;
  };
  for (std::size_t i = 0; i < sph.bodies.size(); ++i)
    consider(sph.bodies[i].temperature, "sph.body[" + std::to_string(i) + "].temperature");
  for (std::size_t i = 0; i < sph.boundaries.size(); ++i)
    if (sph.boundaries[i].temperature)
      consider(*sph.boundaries[i].temperature,
               "sph.boundary[" + std::to_string(i) + "].temperature");
  namespace t = keys::tool;
  namespace f = keys::fem;
  const std::optional<SceneSection> tool = root.optional_section(t::table);
  consider(tool ? tool->number(t::initial_temperature) : *t::initial_temperature.fallback,
           "tool.initial_temperature");
  if (const auto fem = root.optional_section(f::table))
    if (const auto boundary = fem->optional_section(f::boundary_table)) {
      if (boundary->has(f::boundary::dirichlet_temperature))
        consider(boundary->number(f::boundary::dirichlet_temperature, 0.0),
                 "fem.boundary.dirichlet_temperature");
      for (const SceneSection& face : boundary->sections(f::boundary::convection))
        if (face.has(f::boundary::convection_ambient_temperature))
          consider(face.number(f::boundary::convection_ambient_temperature),
                   "fem.boundary.convection.ambient_temperature");
    }
  if (sph.modules.plasticity)
    consider(sph.johnson_cook.melting_temperature, "sph.plasticity.melting_temperature");
  b.max_temperature = margin * highest;
  b.max_temperature_why = "twice the scene's highest temperature, " + why + " = " +
                          with_unit(highest, "K") + "; coupling.max_tool_temperature overrides";
  if (const auto coupling = root.optional_section(keys::coupling::table);
      coupling && coupling->has(keys::coupling::max_tool_temperature)) {
    b.max_temperature = coupling->number(keys::coupling::max_tool_temperature, 0.0);
    b.max_temperature_why = "coupling.max_tool_temperature";
  }
  namespace m = keys::tool_material;
  double density = *m::density.fallback, specific_heat = *m::specific_heat.fallback;
  if (const auto material = tool ? tool->optional_section(t::material_table) : std::nullopt) {
    density = material->number(m::density);
    specific_heat = material->number(m::specific_heat);
  }
  b.tool_heat_capacity = density * specific_heat;
  return b;
}

void ReplyCheck::interface(const coupling::InterfaceDefinition& definition) {
  const double t = definition.initial_temperature;
  if (!(t <= bounds_.max_temperature))
    throw coupling::ProtocolError("interface.initial_temperature",
                                  "at most " + with_unit(bounds_.max_temperature, "K") + " (" +
                                      bounds_.max_temperature_why + ")",
                                  with_unit(t, "K"));
  definition_ = definition;
  // The tool lies inside its boundary, so inside the boundary's bounding box.
  const auto [x0, x1] = std::minmax_element(definition.node_x.begin(), definition.node_x.end());
  const auto [y0, y1] = std::minmax_element(definition.node_y.begin(), definition.node_y.end());
  const double area = definition.node_x.empty() ? 0.0 : (*x1 - *x0) * (*y1 - *y0);
  max_energy_ = bounds_.tool_heat_capacity * bounds_.max_temperature * area;
}

void ReplyCheck::window_sent(const coupling::WorkpieceToTool& w) {
  // The tool's heat rate at nodal temperatures T: sum of the loads minus the contact matrix's
  // terms H T (interface_data.hpp), linear in each T in [0, max_temperature].
  const double t_max = bounds_.max_temperature;
  double loads = 0, low = 0, high = 0;
  for (std::size_t s = 0; s < w.contact_matrix_aa.size(); ++s) {
    loads += w.weighted_temperature_a[s] + w.weighted_temperature_b[s] + w.friction_heat_a[s] +
             w.friction_heat_b[s];
    for (const double c : {w.contact_matrix_aa[s] + w.contact_matrix_ab[s],
                           w.contact_matrix_ab[s] + w.contact_matrix_bb[s]}) {
      low += std::min(0.0, -c * t_max);
      high += std::max(0.0, -c * t_max);
    }
  }
  open_[w.window_index] = {w.length * (loads + low), w.length * (loads + high)};
}

void ReplyCheck::check(const coupling::ToolToWorkpiece& result) {
  const std::string window = "window " + std::to_string(result.window_index);
  const double t_max = bounds_.max_temperature;
  for (std::size_t k = 0; k < result.boundary_temperature.size(); ++k) {
    const double t = result.boundary_temperature[k];
    if (!(t > 0 && t <= t_max))
      throw coupling::ProtocolError(
          "result.boundary_temperature[" + std::to_string(k) + "]",
          "a temperature in (0 K, " + with_unit(t_max, "K") + "] (" + bounds_.max_temperature_why +
              ")",
          with_unit(t, "K"),
          window + ", boundary node " + std::to_string(k) +
              (k < definition_.node_ids.size()
                   ? " (FEM node id " + std::to_string(definition_.node_ids[k]) + ")"
                   : std::string()));
  }
  const auto sent = open_.find(result.window_index);
  if (sent != open_.end()) {
    const HeatRange range = sent->second;
    open_.erase(sent);
    const double slack = relative_slack * (std::abs(range.low) + std::abs(range.high)) + 1e-15;
    const double q = result.heat_into_tool;
    if (!(q >= range.low - slack && q <= range.high + slack))
      throw coupling::ProtocolError(
          "result.heat_into_tool",
          "within [" + with_unit(range.low, "J/m") + ", " + with_unit(range.high, "J/m") +
              "] (the window's loads at tool temperatures in [0 K, " + with_unit(t_max, "K") + "])",
          with_unit(q, "J/m"), window);
  }
  const double e = result.tool_internal_energy;
  if (!(e > 0 && e <= max_energy_ * (1 + relative_slack)))
    throw coupling::ProtocolError("result.tool_internal_energy",
                                  "in (0, " + with_unit(max_energy_, "J/m") +
                                      "] (rho cp of [tool.material] x " + with_unit(t_max, "K") +
                                      " over the bounding box of the tool's boundary; T_ref = 0 K)",
                                  with_unit(e, "J/m"), window);
}

}  // namespace cosim::sph::coupled
