// sph_solver as the workpiece partner of the coupling: the WorkpieceSession handshake, the tool's
// interface definition, the contact model on it, contact forces and heat through the solver's
// external-load hook every step, and one exchange per window in the scene's scheme.
#pragma once

#include <cstdint>
#include <string>

#include "cosim/core/backend.hpp"
#include "cosim/sph/config.hpp"
#include "coupled_config.hpp"

namespace cosim::sph::coupled {

// Returns the exit code (0). Writes energy.csv, probes.csv (particle probes), windows.csv,
// forces.csv (the window's specific forces on the tool) and summary.json into out_dir; prints
// `progress key=value ...` lines for the launcher.
int run_workpiece_partner(const Config& config, const CoupledConfig& coupled,
                          const Backend& backend, const std::string& out_dir,
                          std::uint64_t scene_hash);

}  // namespace cosim::sph::coupled
