// The workpiece's bounds on what the tool partner answers (docs/protocol.md, "What each side
// checks of the other's values"): derived from the scene both sides read, checked before a reply
// touches the particles, the maximum-principle range or the books.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "cosim/core/scene.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/sph/config.hpp"

namespace cosim::sph::coupled {

struct ReplyBounds {
  // [K] the hottest a tool temperature may be: coupling.max_tool_temperature, else twice the
  // highest temperature the scene can make (the Johnson-Cook melting temperature with
  // plasticity; the highest initial, held, tool, Dirichlet or ambient temperature).
  double max_temperature = 0;
  std::string max_temperature_why;  // where the bound comes from, for messages
  // [J/(m3 K)] rho cp of [tool.material] (the FEM's defaults when absent), for the tool's
  // internal energy.
  double tool_heat_capacity = 0;
};

// The bounds of a partnered scene (reads coupling.max_tool_temperature, [tool]'s
// initial_temperature and material, fem.boundary's temperatures; InputError naming file:line).
ReplyBounds read_reply_bounds(const SceneSection& root, const Config& sph);

// Checks the partner's replies against the bounds; PartnerError (a protocol error, exit 3)
// naming the field, the node or window, the value and the bound.
class ReplyCheck {
 public:
  explicit ReplyCheck(ReplyBounds bounds) : bounds_(std::move(bounds)) {}
  // The interface's initial temperature, and the tool's outline for the energy bound.
  void interface(const coupling::InterfaceDefinition& definition);
  // A window sent: the heat its answer may carry (its loads at tool temperatures in
  // [0, max_temperature]).
  void window_sent(const coupling::WorkpieceToTool& loads);
  void check(const coupling::ToolToWorkpiece& result);

 private:
  struct HeatRange {
    double low = 0, high = 0;  // [J/m]
  };
  ReplyBounds bounds_;
  coupling::InterfaceDefinition definition_;
  double max_energy_ = 0;  // [J/m] rho cp T_max over the outline's bounding box
  std::map<std::uint64_t, HeatRange> open_;
};

}  // namespace cosim::sph::coupled
