// StreamFork: a side stream on the backend's device, of high priority so that its blocks start
// before a long main-stream kernel's waiting ones, and the two events that order it against the
// main stream (cudaEventRecord + cudaStreamWaitEvent: the host never waits).
#include "cosim/core/stream_fork.hpp"

#include "cosim/core/cuda_check.hpp"

#if defined(COSIM_HAVE_CUDA)
#include <cuda_runtime_api.h>
#endif

namespace cosim {

struct StreamFork::Events {
#if defined(COSIM_HAVE_CUDA)
  cudaEvent_t forked = nullptr, joined = nullptr;
#endif
};

StreamFork::StreamFork(const Backend& main)
    : main_(main),
      side_(main.is_cuda() ? Backend::cuda(main.device(), StreamPriority::high) : main) {
  events_ = std::make_unique<Events>();
#if defined(COSIM_HAVE_CUDA)
  if (main_.is_cuda()) {
    COSIM_CUDA_CHECK(cudaEventCreateWithFlags(&events_->forked, cudaEventDisableTiming));
    COSIM_CUDA_CHECK(cudaEventCreateWithFlags(&events_->joined, cudaEventDisableTiming));
  }
#endif
}

StreamFork::~StreamFork() {
#if defined(COSIM_HAVE_CUDA)
  if (main_.is_cuda()) {
    // The side's work must be done before whatever it used is freed on the main stream.
    if (events_->joined) cudaStreamSynchronize(static_cast<cudaStream_t>(side_.stream()));
    if (events_->forked) cudaEventDestroy(events_->forked);
    if (events_->joined) cudaEventDestroy(events_->joined);
  }
#endif
}

void StreamFork::fork() {
#if defined(COSIM_HAVE_CUDA)
  if (!main_.is_cuda()) return;
  COSIM_CUDA_CHECK(cudaEventRecord(events_->forked, static_cast<cudaStream_t>(main_.stream())));
  COSIM_CUDA_CHECK(
      cudaStreamWaitEvent(static_cast<cudaStream_t>(side_.stream()), events_->forked, 0));
  pending_ = true;
#endif
}

void StreamFork::join() {
  if (!pending_) return;
  join_into(main_);
  pending_ = false;
}

void StreamFork::join_into(const Backend& waiter) {
#if defined(COSIM_HAVE_CUDA)
  if (!pending_ || !waiter.is_cuda()) return;
  COSIM_CUDA_CHECK(cudaEventRecord(events_->joined, static_cast<cudaStream_t>(side_.stream())));
  COSIM_CUDA_CHECK(
      cudaStreamWaitEvent(static_cast<cudaStream_t>(waiter.stream()), events_->joined, 0));
#else
  (void)waiter;
#endif
}

}  // namespace cosim
