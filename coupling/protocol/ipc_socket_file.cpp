// The socket file of an ipc:// endpoint: the folder and file checks of both sides, the binding
// side's refusal of a live socket and removal of a stale one
// (coupling/protocol/ipc_socket_file.hpp).
#include "ipc_socket_file.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "cosim/core/errors.hpp"

namespace cosim::coupling::ipc {
namespace {

std::string mode_text(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", unsigned(mode & 07777));
  return text;
}

std::string uid_text(uid_t uid) { return "uid " + std::to_string(uid); }

std::string folder_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == 0 || slash == std::string::npos ? std::string("/") : path.substr(0, slash);
}

constexpr mode_t others_write = S_IWGRP | S_IWOTH;

// Whether a process listens on the socket `path` (a test connect(2) that is not refused).
bool someone_listens(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return true;  // cannot tell: treat it as taken
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  const bool connected = ::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  const bool refused = !connected && errno == ECONNREFUSED;
  ::close(fd);
  return !refused;
}

}  // namespace

Found check_socket_file(const std::string& endpoint, const std::string& path, ChannelRole role) {
  const std::string where = "coupling endpoint '" + endpoint + "': ";
  const uid_t me = ::geteuid();
  const std::string folder = folder_of(path);
  struct stat dir {};
  if (::stat(folder.c_str(), &dir) != 0) return Found::nothing;  // nothing there to trust yet
  if (dir.st_uid != me && dir.st_uid != 0)
    throw InputError(where + "the folder " + folder + " belongs to " + uid_text(dir.st_uid) +
                     ", not to this user (" + uid_text(me) +
                     ") or root: refused (its owner could put another socket there); use a "
                     "folder of your own, mode 0700");
  const bool shared = (dir.st_mode & others_write) != 0;
  if (shared && (dir.st_mode & S_ISVTX) == 0)
    throw InputError(where + "the folder " + folder + " has mode " + mode_text(dir.st_mode) +
                     ": group or others may write in it and it has no sticky bit: refused "
                     "(anyone could replace the socket); use a folder of your own, mode 0700");
  struct stat file {};
  if (::lstat(path.c_str(), &file) != 0) return Found::nothing;
  const bool bind = role == ChannelRole::bind;
  if (!S_ISSOCK(file.st_mode))
    throw InputError(where + path + " exists and is not a socket: refused (" +
                     (bind ? "binding would delete it" : "it is no coupling endpoint") + ")");
  // A partner may run as root (connecting to it is safe); a socket to replace must be ours.
  const bool root_allowed = !bind && !shared;
  if (file.st_uid != me && !(root_allowed && file.st_uid == 0))
    throw InputError(
        where + path + " is a socket of " + uid_text(file.st_uid) + ", not of this user (" +
        uid_text(me) + ")" +
        (shared ? " in the shared folder " + folder + " (mode " + mode_text(dir.st_mode) + ")"
         : root_allowed ? std::string(" or root")
                        : std::string()) +
        ": refused (" +
        (bind ? "another user's socket is not ours to replace"
              : "the partner's socket must be this user's own") +
        ")");
  if (!bind && (file.st_mode & others_write) != 0)
    throw InputError(where + path + " has mode " + mode_text(file.st_mode) +
                     ": group or others may connect to it: refused (a coupling socket is its "
                     "owner's only; the binding side makes it 0600)");
  return Found::socket;
}

void prepare_bind(const std::string& endpoint, const std::string& path) {
  if (check_socket_file(endpoint, path, ChannelRole::bind) == Found::nothing) return;
  if (someone_listens(path))
    throw PartnerError("coupling endpoint '" + endpoint +
                       "': another process listens on it: refused (another run uses it?)");
  ::unlink(path.c_str());  // a stale socket of ours
}

bool remove_if_stale_and_ours(const std::string& path) noexcept {
  struct stat file {};
  if (::lstat(path.c_str(), &file) != 0 || !S_ISSOCK(file.st_mode) || file.st_uid != ::geteuid())
    return false;
  if (someone_listens(path)) return false;
  return ::unlink(path.c_str()) == 0;
}

}  // namespace cosim::coupling::ipc
