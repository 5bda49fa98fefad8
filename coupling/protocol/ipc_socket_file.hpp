// The rules for the socket file of an ipc:// endpoint, one checker for the side that binds and the
// side that connects: whose folder, whose socket, who may write to it (docs/protocol.md, Security).
#pragma once

#include <string>

#include "cosim/coupling/channel.hpp"

namespace cosim::coupling::ipc {

// What `check_socket_file` found at the path.
enum class Found { nothing, socket };

// Checks the socket file `path` of `endpoint` and its folder before `role` uses them, and throws
// cosim::InputError (exit 2) naming the path and what is wrong:
// - the folder belongs to this user or root, and group and others may not write in it, unless it
//   has the sticky bit (a shared folder such as /tmp: then the socket must be this user's own);
// - a file at the path is a socket (not a regular file, a link or a FIFO) of this user's; to
//   connect, also one of root's outside a shared folder (a partner may run as root), and one
//   that group and others may not write to (connect to).
// A missing folder or file passes (binding reports a missing folder; a connecting side waits for
// the file). With these rules nobody but this user and root can replace a socket once checked.
Found check_socket_file(const std::string& endpoint, const std::string& path, ChannelRole role);

// Before binding: check_socket_file; then a socket another process listens on is refused
// (cosim::PartnerError, exit 3: no takeover) and a stale one (nobody listens) is removed.
void prepare_bind(const std::string& endpoint, const std::string& path);

// Removes `path` when it is a socket of this user's that nobody listens on (left by a killed
// binding side, or our own closed one); true when removed. Anything else is left as it is.
bool remove_if_stale_and_ours(const std::string& path) noexcept;

}  // namespace cosim::coupling::ipc
