// The tool as the workpiece's coupled run sees it: the FEM partner over the coupling channel
// (remote_tool), or a rigid tool in this process held at its initial temperature (rigid_tool:
// no FEM partner, `sph_solver` alone or `launch/cosim --fem none`), behind one interface.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "cosim/core/scene.hpp"
#include "cosim/coupling/channel.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/coupling/session.hpp"
#include "cosim/coupling/tool_shape.hpp"
#include "cosim/coupling/window_scheme.hpp"
#include "reply_bounds.hpp"

namespace cosim::sph::coupled {

class ToolPartner : public coupling::ToolLink {
 public:
  virtual ~ToolPartner() = default;
  // The handshake (with a partner) and the tool's boundary, once.
  virtual coupling::InterfaceDefinition start() = 0;
  // For the log and summary.json: "fem_solver 0.1.0 (protocol 1.0) on ipc://..." or "rigid tool".
  virtual std::string description() const = 0;
  virtual std::string name() const = 0;  // "fem_solver", "rigid_tool", ...
  virtual bool rigid() const = 0;
  // send_window, receive_window_result: coupling::ToolLink's (the window scheme's view).
  virtual void finish() = 0;
  // Best effort, never throws: tells a partner why the run stops.
  virtual void abort(const std::string& reason) noexcept = 0;
};

// The FEM partner over the channel; its replies are checked against `bounds` (exit 3 beyond).
std::unique_ptr<ToolPartner> remote_tool(const coupling::ChannelOptions& channel,
                                         const coupling::SolverIdentity& self,
                                         const ReplyBounds& bounds);

// A rigid tool of the scene's [tool] shape, placed and moving as [tool] says, held at its
// initial temperature: it takes every joule the particles give it (an isothermal sink; its
// "internal energy" in the books is that heat), and answers every window with the same
// boundary temperatures. Its outline: cosim::contact::make_tool_outline, faces split into
// segments of `segment_length`.
struct RigidToolConfig {
  coupling::ToolShape shape;
  std::array<double, 2> initial_position{};  // [m] tool-frame origin at t = 0
  std::array<double, 2> velocity{};          // [m/s]
  double temperature = 300;                  // [K]
  double segment_length = 0;                 // [m]
};

// Reads [tool]'s shape, initial_position, velocity and initial_temperature. The FEM partner's
// keys ([fem], the tool's mesh and material, a [coupling.channel] the scene wrote) would not be
// used: refused (InputError naming the key) unless `partner_tables_unused` (sph_solver
// --rigid-tool, launch/cosim --fem none), when they are skipped with a log line naming them.
RigidToolConfig read_rigid_tool(const SceneSection& root, double particle_spacing,
                                bool partner_tables_unused);
std::unique_ptr<ToolPartner> rigid_tool(const RigidToolConfig& config);

}  // namespace cosim::sph::coupled
