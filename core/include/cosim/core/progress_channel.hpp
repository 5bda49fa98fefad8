// The progress channel: `progress key=value ...` lines written to a file descriptor the launcher
// gave (--progress-fd), its own pipe, so no text in the log (where a partner's strings may go)
// can pass for progress.
#pragma once

#include <string>

namespace cosim {

// Takes `fd` as the progress channel (-1: none). InputError when it is not an open descriptor
// open for writing. The descriptor is made non-blocking and SIGPIPE ignored: a reader that is
// slow or gone loses lines, it never stalls or ends the run.
void open_progress_channel(int fd);

// Writes "progress " + fields + "\n" in one write to the channel, when there is one.
void report_progress(const std::string& fields) noexcept;

}  // namespace cosim
