// forall_lanes: a group of lanes per index sums a variable-length segment; the total (exact in
// integers) reaches every lane of the group, for every group size and on each backend.
#include <gtest/gtest.h>

#include <cstdint>
#include <utility>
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

// Lanes::first(w): the first w lanes of a larger group sum a segment of inexact terms to the same
// bits as a group of w lanes launched as such (the sums' order is the lane count's, not the
// launch's), and every lane of the part gets the total.
TEST_P(ForallLanes, TheFirstLanesOfAGroupSumAsAGroupOfTheirOwn) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  const std::size_t n = 3001;
  std::vector<std::uint32_t> begin(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) begin[i + 1] = begin[i] + std::uint32_t(i % 45);
  const DeviceArray<std::uint32_t> offsets(b, std::span<const std::uint32_t>(begin));
  const std::uint32_t* o = offsets.data();
  // 1 / (k + 1): the rounding of every partial sum depends on the order of the additions.
  auto segment_sums = [&](unsigned launched, unsigned width) {
    DeviceArray<double> first(b, n), last(b, n);
    first.set_zero();
    last.set_zero();
    double* to_first = first.data();
    double* to_last = last.data();
    forall_lanes(b, n, launched, [=] COSIM_LAMBDA(std::size_t i, Lanes group) {
      if (group.rank >= width) return;
      const Lanes g = group.first(width);
      double s = 0;
      for (std::uint32_t k = o[i] + g.rank; k < o[i + 1]; k += g.size) s += 1.0 / (k + 1.0);
      s = g.sum(s);
      if (g.leader()) to_first[i] = s;
      if (g.rank == g.size - 1) to_last[i] = s;
    });
    b.synchronize();
    return std::make_pair(first.to_host(), last.to_host());
  };
  for (unsigned width : {1u, 2u, 4u, 8u, 16u}) {
    const auto alone = segment_sums(width, width);
    for (unsigned launched = width * 2; launched <= 32; launched *= 2) {
      const auto part = segment_sums(launched, width);
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(part.first[i], alone.first[i])
            << "width " << width << " of " << launched << " lanes, i=" << i;
        ASSERT_EQ(part.second[i], alone.first[i])
            << "width " << width << " of " << launched << " lanes, i=" << i << " (last lane)";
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
