// A second CUDA stream beside a backend's, for work that the backend's next kernels need not
// wait for (fork: the side waits for what the main stream queued so far; join: the main stream's
// later work waits for the side's), with events and no host wait. The side stream has high
// priority (StreamPriority::high): its short kernels start beside a long main-stream kernel
// instead of after all of its blocks. On the CPU both are the one backend and fork / join do
// nothing (its work runs in order).
#pragma once

#include <memory>

#include "cosim/core/backend.hpp"

namespace cosim {

class StreamFork {
 public:
  explicit StreamFork(const Backend& main);
  ~StreamFork();
  StreamFork(const StreamFork&) = delete;
  StreamFork& operator=(const StreamFork&) = delete;

  // The backend whose work runs on the side stream (the main one on the CPU).
  const Backend& side() const noexcept { return side_; }
  // Work queued on side() from now on starts after the main stream's work queued so far.
  void fork();
  // The main stream's work queued from now on starts after the side's queued so far (only if
  // something was forked since the last join).
  void join();
  // `waiter`'s work queued from now on starts after the side's queued so far (another stream's
  // wait, e.g. a second side stream's; the main stream still joins for itself).
  void join_into(const Backend& waiter);

 private:
  struct Events;
  Backend main_, side_;
  std::unique_ptr<Events> events_;
  bool pending_ = false;
};

}  // namespace cosim
