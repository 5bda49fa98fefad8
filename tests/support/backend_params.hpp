// Test helper: run a test on every backend; the CUDA case skips, saying so, without a GPU.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "cosim/core/backend.hpp"

namespace cosim::testing {

class OnEachBackend : public ::testing::TestWithParam<BackendKind> {
 protected:
  // The backend under test; GTEST_SKIP()s the CUDA case where there is no CUDA build or GPU.
  Backend backend() {
    if (GetParam() == BackendKind::cpu) return Backend::cpu();
    if (!cuda_compiled()) {
      ADD_FAILURE() << "internal: CUDA case requested in a CPU-only build";
      return Backend::cpu();
    }
    return Backend::cuda(0);
  }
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
