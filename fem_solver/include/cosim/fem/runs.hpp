// The two ways fem_solver runs: standalone (prescribed contact data from the scene) and as the
// tool partner of the coupling protocol (one solve per window of the workpiece's data).
#pragma once

#include <cstdint>
#include <string>

#include "cosim/core/backend.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/coupling/channel.hpp"
#include "cosim/fem/tool_model.hpp"

namespace cosim::fem {

// Runs [0, end_time] with the scene's prescribed contact; writes the outputs into out_dir.
int run_standalone(const ToolModel& model, const Backend& backend, const std::string& out_dir,
                   std::uint64_t scene_hash);

// Runs as the coupling's tool partner: handshake, sends the mesh boundary as the interface
// definition, then per window takes the workpiece's interface data, advances the window
// (length / time_step steps, which must be a whole number) and answers with the boundary
// temperatures and the window's heat books, until the partner finishes. Writes the outputs
// into out_dir. A failure sends an abort to the partner before it is rethrown.
int run_tool_partner(const ToolModel& model, const Backend& backend,
                     const coupling::ChannelOptions& channel, const std::string& out_dir,
                     std::uint64_t scene_hash);

}  // namespace cosim::fem
