// The progress channel's descriptor and writes (progress_channel.hpp).
#include "cosim/core/progress_channel.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <csignal>

#include "cosim/core/errors.hpp"

namespace cosim {

namespace {
int channel_fd = -1;
}

void open_progress_channel(int fd) {
  if (fd < 0) return;
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || (flags & O_ACCMODE) == O_RDONLY)
    throw InputError("--progress-fd " + std::to_string(fd) +
                     ": not a file descriptor open for writing in this process");
  ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);  // not handed on to what this process starts (gmsh)
  std::signal(SIGPIPE, SIG_IGN);
  channel_fd = fd;
}

void report_progress(const std::string& fields) noexcept {
  if (channel_fd < 0) return;
  const std::string line = "progress " + fields + "\n";
  // One write of a line under PIPE_BUF is atomic on a pipe: whole or not at all.
  [[maybe_unused]] const ssize_t written = ::write(channel_fd, line.data(), line.size());
}

}  // namespace cosim
