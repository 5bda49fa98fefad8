// The workpiece's run with a tool: the scene's tool partner (the FEM over the channel, or a rigid
// tool in this process), the contact model on its boundary, contact forces and heat every SPH
// step, and one exchange per window in the scene's scheme.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "cosim/core/backend.hpp"
#include "cosim/coupling/cutting_scene.hpp"
#include "cosim/sph/config.hpp"
#include "coupled_config.hpp"
#include "tool_partner.hpp"

namespace cosim::sph::coupled {

// Returns the exit code (0). Writes forces.csv (the window's forces on the tool over the cut
// length), energy.csv (the books and the work balance), windows.csv, probes.csv and particle
// frames (particles.pvd; particles_last_good.vtu on a numerical failure) and summary.json (on
// every exit, with the status) into out_dir; prints `progress key=value ...` lines for the
// launcher. `cut`: the plan of a [cutting] scene, for its headline results.
int run_coupled(const Config& config, const CoupledConfig& coupled, ToolPartner& tool,
                const std::optional<coupling::CuttingPlan>& cut, const Backend& backend,
                const std::string& out_dir, std::uint64_t scene_hash);

}  // namespace cosim::sph::coupled
