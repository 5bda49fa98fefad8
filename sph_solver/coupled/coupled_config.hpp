// What a coupled scene asks of the workpiece side beyond [sph]: the [coupling] table (scheme,
// window length in SPH steps, channel) and the [contact] table, read and checked at the door.
//
//   [coupling] scheme = "serial_explicit" | "parallel_explicit" | "subcycling"
//              window_steps = N            SPH steps per coupling window, 1 .. 1e6
//              conservative = true         the workpiece takes back the heat the tool did not
//                                          book (see docs/coupling.md), so both books agree
//              max_tool_temperature = T    [K] the hottest tool temperature a partner may
//                                          answer (default: reply_bounds.hpp)
//   [coupling.channel] ...                 see cosim/coupling/channel.hpp
//   [contact] ...                          see cosim/contact/contact_parameters.hpp
#pragma once

#include <cstdint>
#include <string>

#include "cosim/contact/contact_parameters.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/coupling/channel.hpp"
#include "cosim/coupling/window_scheme.hpp"
#include "cosim/sph/config.hpp"
#include "reply_bounds.hpp"

namespace cosim::sph::coupled {

using coupling::Scheme;  // the window scheme (cosim/coupling/window_scheme.hpp)

struct CoupledConfig {
  Scheme scheme = Scheme::serial_explicit;
  std::int64_t window_steps = 1;
  double window_length = 0;  // [s] window_steps * sph.time.max_dt
  std::int64_t windows = 0;  // sph.time.end / window_length (a whole number)
  bool conservative = true;
  contact::ContactParameters contact;
  coupling::ChannelOptions channel;  // role connect; endpoint from the scene or the command line
  ReplyBounds reply;  // a partner's replies are checked against these (reply_bounds.hpp)
};

// Which tool the run has: the FEM partner over the channel, or a rigid tool in this process.
enum class ToolKind { partner, rigid };

// Reads [coupling] and [contact] (and, with a partner, fem.time_step, to check the window against
// it, and [coupling.channel]); skips the rest of the FEM's tables; InputError naming file:line
// and the allowed range. A rigid tool needs no [coupling] (windows of one step) and uses no
// channel or [fem] (skipped, with a log line).
CoupledConfig read_coupled_config(const SceneSection& root, const Config& sph,
                                  const std::string& endpoint_override, ToolKind tool);

}  // namespace cosim::sph::coupled
