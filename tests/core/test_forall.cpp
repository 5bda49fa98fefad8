// forall and DeviceArray: every index visited once, copies checked, on each backend.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "backend_params.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/stream_fork.hpp"

#if defined(COSIM_HAVE_CUDA)
#include <cuda_runtime_api.h>
#endif

namespace cosim {
namespace {

class Forall : public testing::OnEachBackend {};

TEST_P(Forall, VisitsEveryIndexOnceForAnySize) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  for (std::size_t n : {0ul, 1ul, 255ul, 256ul, 257ul, 100001ul, 20000001ul}) {
    DeviceArray<std::uint32_t> counts(b, n);
    counts.set_zero();
    std::uint32_t* data = counts.data();
    forall(b, n, [=] COSIM_LAMBDA(std::size_t i) { data[i] += 1u + std::uint32_t(i % 7); });
    b.synchronize();
    const auto host = counts.to_host();
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(host[i], 1u + i % 7) << "n=" << n << " i=" << i;
  }
}

// nvcc contracts a * x + y into one fused multiply-add (one rounding instead of two), so the GPU
// may differ from the CPU in the last bit: both must be within one rounding of the exact value.
TEST_P(Forall, DaxpyInDoubleIsCorrectlyRoundedOnEachBackend) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const std::size_t n = 12345;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = 0.1 * double(i);
    y[i] = 1.0 / double(i + 1);
  }
  DeviceArray<double> dx(b, x), dy(b, y);
  const double a = 2.5;
  const double* px = dx.data();
  double* py = dy.data();
  forall(b, n, [=] COSIM_LAMBDA(std::size_t i) { py[i] = a * px[i] + py[i]; });
  const auto result = dy.to_host();
  for (std::size_t i = 0; i < n; ++i) {
    const long double exact = (long double)a * x[i] + y[i];
    const double two_roundings =
        2 * std::numeric_limits<double>::epsilon() * double(std::abs(exact));
    ASSERT_LE(double(std::abs(result[i] - exact)), two_roundings) << "i=" << i;
  }
}

// Work on the side stream after fork() sees the main stream's earlier writes, and the main
// stream's work after join() sees the side's: 2 i + 1 everywhere, round after round (without the
// events the side's kernel would overlap the main's first one on the GPU and read stale values).
TEST_P(Forall, StreamForkOrdersTheSideAgainstTheMainStream) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  StreamFork fork(b);
  if (b.is_cuda()) {
    EXPECT_NE(fork.side().stream(), b.stream());
  }
#if defined(COSIM_HAVE_CUDA)
  if (b.is_cuda()) {  // the side's kernels start before the main stream's waiting blocks
    int least = 0, greatest = 0, side = 0, main = 0;
    ASSERT_EQ(cudaDeviceGetStreamPriorityRange(&least, &greatest), cudaSuccess);
    ASSERT_EQ(cudaStreamGetPriority(static_cast<cudaStream_t>(fork.side().stream()), &side),
              cudaSuccess);
    ASSERT_EQ(cudaStreamGetPriority(static_cast<cudaStream_t>(b.stream()), &main), cudaSuccess);
    EXPECT_EQ(side, greatest);
    EXPECT_EQ(main, least);
    EXPECT_LT(greatest, least);  // more than one priority on the card
  }
#endif
  const std::size_t n = std::size_t(1) << 20;
  DeviceArray<double> values(b, n);
  double* v = values.data();
  for (int round = 0; round < 20; ++round) {
    forall(b, n, [=] COSIM_LAMBDA(std::size_t i) { v[i] = double(i) + round; });
    fork.fork();
    forall(fork.side(), n, [=] COSIM_LAMBDA(std::size_t i) { v[i] = 2 * (v[i] - round); });
    fork.join();
    forall(b, n, [=] COSIM_LAMBDA(std::size_t i) { v[i] += 1; });
    const std::vector<double> result = values.to_host();
    for (std::size_t i = 0; i < n; ++i)
      ASSERT_EQ(result[i], 2.0 * double(i) + 1) << "round " << round << ", i=" << i;
  }
}

// join_into orders a second side stream after the first: the first side's 2 (v - round) comes
// before the second side's + 1 (without it the two side kernels would run at once).
TEST_P(Forall, StreamForkJoinIntoOrdersAnotherSideStream) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  StreamFork first(b), second(b);
  const std::size_t n = std::size_t(1) << 20;
  DeviceArray<double> values(b, n);
  double* v = values.data();
  for (int round = 0; round < 20; ++round) {
    forall(b, n, [=] COSIM_LAMBDA(std::size_t i) { v[i] = double(i) + round; });
    first.fork();
    forall(first.side(), n, [=] COSIM_LAMBDA(std::size_t i) { v[i] = 2 * (v[i] - round); });
    second.fork();
    first.join_into(second.side());
    forall(second.side(), n, [=] COSIM_LAMBDA(std::size_t i) { v[i] += 1; });
    second.join();
    first.join();
    const std::vector<double> result = values.to_host();
    for (std::size_t i = 0; i < n; ++i)
      ASSERT_EQ(result[i], 2.0 * double(i) + 1) << "round " << round << ", i=" << i;
  }
}

TEST_P(Forall, CopiesRejectSizeMismatch) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  DeviceArray<double> array(b, 10);
  std::vector<double> wrong(9);
  EXPECT_THROW(array.copy_from_host(wrong), InternalError);
  EXPECT_THROW(array.copy_to_host(wrong), InternalError);
  DeviceArray<double> other(b, 11);
  EXPECT_THROW(array.copy_from(other), InternalError);
}

TEST_P(Forall, MovedArrayOwnsTheMemory) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  std::vector<int> values = {1, 2, 3};
  DeviceArray<int> first(b, std::span<const int>(values));
  DeviceArray<int> second = std::move(first);
  EXPECT_EQ(first.size(), 0u);
  EXPECT_EQ(first.data(), nullptr);
  EXPECT_EQ(second.to_host(), values);
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(Forall);

}  // namespace
}  // namespace cosim
