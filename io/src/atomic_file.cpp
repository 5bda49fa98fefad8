// Whole-or-absent files (atomic_file.hpp).
#include "cosim/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "cosim/core/errors.hpp"

namespace cosim::io {

std::string write_failure(const std::string& path, int error) {
  return path + ": " + (error ? std::strerror(error) : "a write failed");
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), temporary_(path_ + ".tmp") {
  file_ = std::fopen(temporary_.c_str(), "w");
  if (!file_) throw InputError("cannot open " + write_failure(temporary_, errno));
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_) ::unlink(temporary_.c_str());
}

void AtomicFile::commit() {
  // A write that failed before left its errno (nothing since has cleared it; 0 when unknown).
  const bool failed_before = std::ferror(file_) != 0;
  int error = failed_before ? errno : 0;
  const bool flushed = std::fflush(file_) == 0;
  if (!flushed) error = errno;
  const bool closed = std::fclose(file_) == 0;
  if (!closed && flushed) error = errno;
  file_ = nullptr;
  if (failed_before || !flushed || !closed) {
    ::unlink(temporary_.c_str());
    throw InputError("cannot write " + write_failure(path_, error));
  }
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0) {
    error = errno;
    ::unlink(temporary_.c_str());
    throw InputError("cannot rename " + temporary_ + " to " + write_failure(path_, error));
  }
  committed_ = true;
}

}  // namespace cosim::io
