// Backend selection: cpu, cuda, auto and bad requests.
#include <gtest/gtest.h>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"

namespace cosim {
namespace {

TEST(BackendSelection, CpuIsAlwaysAvailable) {
  const Backend backend = select_backend("cpu");
  EXPECT_EQ(backend.kind(), BackendKind::cpu);
  EXPECT_NE(backend.description().find("cpu"), std::string::npos);
  EXPECT_NO_THROW(backend.synchronize());
}

TEST(BackendSelection, AutoPicksCudaExactlyWhenAGpuIsPresent) {
  const Backend backend = select_backend("auto");
  const bool gpu = cuda_compiled() && cuda_device_count() > 0;
  EXPECT_EQ(backend.kind(), gpu ? BackendKind::cuda : BackendKind::cpu);
}

TEST(BackendSelection, CudaWithoutGpuIsABadInputError) {
  if (cuda_compiled() && cuda_device_count() > 0) {
    const Backend backend = select_backend("cuda");
    EXPECT_EQ(backend.kind(), BackendKind::cuda);
    EXPECT_FALSE(backend.device_name().empty());
    EXPECT_THROW(select_backend("cuda", cuda_device_count()), InputError);
    return;
  }
  EXPECT_THROW(select_backend("cuda"), InputError);
}

TEST(BackendSelection, UnknownNameNamesTheAllowedValues) {
  try {
    select_backend("gpu");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("cpu, cuda, auto"), std::string::npos);
    EXPECT_EQ(error.exit_code(), 2);
  }
}

}  // namespace
}  // namespace cosim
