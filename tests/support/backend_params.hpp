// Test helper: run a test on every backend; the CUDA case skips, saying so, without a GPU.
#pragma once

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "cosim/core/backend.hpp"

namespace cosim::testing {

class OnEachBackend : public ::testing::TestWithParam<BackendKind> {
 protected:
  // The backend under test, one per test: every call returns a copy of the same Backend, so
  // everything a test builds works on one stream. (Each Backend::cuda() makes a stream of its
  // own, and work on two streams is not ordered: a model built on one backend() and arrays on
  // another let the arrays' copy to the host overtake the model's kernel; the tilted-face
  // friction test read half-written results that way on the H100.)
  Backend backend() {
    if (!backend_) backend_ = make_backend();
    return *backend_;
  }

 private:
  Backend make_backend() const {
    if (GetParam() == BackendKind::cpu) return Backend::cpu();
    if (!cuda_compiled()) {
      ADD_FAILURE() << "internal: CUDA case requested in a CPU-only build";
      return Backend::cpu();
    }
    return Backend::cuda(0);
  }
  std::optional<Backend> backend_;
};

inline std::string backend_name(const ::testing::TestParamInfo<BackendKind>& info) {
  return to_string(info.param);
}

}  // namespace cosim::testing

// Skips the CUDA instance of a test, saying why, where no GPU (or no CUDA build) is present.
#define COSIM_SKIP_WITHOUT_GPU()                                                         \
  do {                                                                                   \
    if (GetParam() == ::cosim::BackendKind::cuda && !::cosim::cuda_compiled())           \
      GTEST_SKIP() << "CUDA backend not tested: this build has no CUDA";                 \
    if (GetParam() == ::cosim::BackendKind::cuda && ::cosim::cuda_device_count() == 0)   \
      GTEST_SKIP() << "CUDA backend not tested: no CUDA device on this machine";         \
  } while (0)

#define COSIM_INSTANTIATE_ON_EACH_BACKEND(suite)                                          \
  INSTANTIATE_TEST_SUITE_P(Backends, suite,                                              \
                           ::testing::Values(::cosim::BackendKind::cpu,                  \
                                             ::cosim::BackendKind::cuda),                \
                           ::cosim::testing::backend_name)
