// forall_lanes: a group of lanes per index sums a variable-length segment; the total (exact in
// integers) reaches every lane of the group, for every group size and on each backend.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "backend_params.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall_lanes.hpp"

namespace cosim {
namespace {

class ForallLanes : public testing::OnEachBackend {};

TEST_P(ForallLanes, EveryLaneOfAGroupGetsTheSegmentSum) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  for (std::size_t n : {1ul, 257ul, 10001ul}) {
    // Segment i holds the integers begin[i] ... begin[i+1]-1, of length i % 70 (0 to 69).
    std::vector<std::uint32_t> begin(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) begin[i + 1] = begin[i] + std::uint32_t(i % 70);
    std::vector<double> expected(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = begin[i]; k < begin[i + 1]; ++k) expected[i] += double(k);
    const DeviceArray<std::uint32_t> offsets(b, std::span<const std::uint32_t>(begin));
    for (unsigned lanes : {1u, 2u, 4u, 8u, 16u, 32u}) {
      DeviceArray<double> first(b, n), last(b, n);
      first.set_zero();
      last.set_zero();
      const std::uint32_t* o = offsets.data();
      double* to_first = first.data();
      double* to_last = last.data();
      forall_lanes(b, n, lanes, [=] COSIM_LAMBDA(std::size_t i, Lanes g) {
        double s = 0;
        for (std::uint32_t k = o[i] + g.rank; k < o[i + 1]; k += g.size) s += double(k);
        s = g.sum(s);
        if (g.leader()) to_first[i] = s;
        if (g.rank == g.size - 1) to_last[i] = s;
      });
      b.synchronize();
      const auto a = first.to_host(), z = last.to_host();
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(a[i], expected[i]) << "n=" << n << " lanes=" << lanes << " i=" << i;
        ASSERT_EQ(z[i], expected[i]) << "n=" << n << " lanes=" << lanes << " i=" << i;
      }
    }
  }
}

TEST_P(ForallLanes, RejectsAGroupSizeThatIsNotAPowerOfTwoUpTo32) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  for (unsigned lanes : {0u, 3u, 64u})
    EXPECT_THROW(forall_lanes(b, 10, lanes, [=] COSIM_LAMBDA(std::size_t, Lanes) {}),
                 InternalError);
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(ForallLanes);

}  // namespace
}  // namespace cosim
