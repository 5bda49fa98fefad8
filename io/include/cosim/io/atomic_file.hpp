// A file that is whole or absent: written to PATH.tmp, flushed and renamed onto PATH by commit();
// the temporary is removed when it is not committed (an error midway, a full disk).
#pragma once

#include <cstdio>
#include <string>

namespace cosim::io {

// "PATH: No space left on device": what failed to be written, and why (errno).
std::string write_failure(const std::string& path, int error);

class AtomicFile {
 public:
  // Opens PATH.tmp for writing; InputError naming it when it cannot.
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* get() const noexcept { return file_; }
  // Flushes, closes and renames into place; InputError "cannot write PATH: reason" (the
  // temporary removed) when any write failed. A full disk is bad input here: exit code 2.
  void commit();

 private:
  std::string path_, temporary_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

}  // namespace cosim::io
