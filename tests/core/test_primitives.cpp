// Each parallel primitive against a plain serial answer on random data of several sizes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "backend_params.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/primitives.hpp"

namespace cosim {
namespace {

// Sizes: empty, one, around a block (256) and a CUB tile, and a few large, odd ones.
const std::vector<std::size_t> sizes = {0, 1, 2, 255, 256, 257, 1000, 4097, 65537, 1000003};

class Primitives : public testing::OnEachBackend {};

template <class T>
std::vector<T> random_values(std::size_t n, std::uint64_t seed, T lo, T hi) {
  std::mt19937_64 rng(seed);
  std::vector<T> values(n);
  if constexpr (std::is_floating_point_v<T>) {
    std::uniform_real_distribution<T> dist(lo, hi);
    for (auto& v : values) v = dist(rng);
  } else {
    std::uniform_int_distribution<T> dist(lo, hi);
    for (auto& v : values) v = dist(rng);
  }
  return values;
}

template <class Key, class Value>
void check_sort(const Backend& backend, std::size_t n, Key max_key, int key_bits) {
  auto keys = random_values<Key>(n, 17 + n, 0, max_key);
  std::vector<Value> values(n);
  std::iota(values.begin(), values.end(), Value(0));
  // Serial answer: a stable sort of the (key, original index) pairs.
  std::vector<std::pair<Key, Value>> expected(n);
  for (std::size_t i = 0; i < n; ++i) expected[i] = {keys[i], values[i]};
  std::stable_sort(expected.begin(), expected.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });

  DeviceArray<Key> device_keys(backend, keys);
  DeviceArray<Value> device_values(backend, values);
  sort_by_key(backend, device_keys.data(), device_values.data(), n, key_bits);
  const auto sorted_keys = device_keys.to_host();
  const auto sorted_values = device_values.to_host();
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(sorted_keys[i], expected[i].first) << "n=" << n << " i=" << i;
    ASSERT_EQ(sorted_values[i], expected[i].second) << "n=" << n << " i=" << i << " (stability)";
  }
}

TEST_P(Primitives, SortByKey32And64BitKeysIsStable) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  for (std::size_t n : sizes) {
    check_sort<std::uint32_t, std::uint32_t>(b, n, 1000u, 32);  // many equal keys: tests stability
    check_sort<std::uint32_t, std::uint32_t>(b, n, (1u << 20) - 1, 20);
    check_sort<std::uint64_t, std::uint32_t>(b, n, ~std::uint64_t(0), 64);
    check_sort<std::uint32_t, std::uint64_t>(b, n, ~std::uint32_t(0), 32);
  }
}

TEST_P(Primitives, SortRejectsBadKeyBits) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  DeviceArray<std::uint32_t> keys(b, 4), values(b, 4);
  EXPECT_THROW(sort_by_key(b, keys.data(), values.data(), 4, 33), InternalError);
  EXPECT_THROW(sort_by_key(b, keys.data(), values.data(), 4, 0), InternalError);
}

template <class T>
void check_scan(const Backend& backend, std::size_t n, bool in_place) {
  const auto input = random_values<T>(n, 5 + n, T(0), T(100));
  std::vector<T> expected(n);
  T running = T(0);
  for (std::size_t i = 0; i < n; ++i) {
    expected[i] = running;
    running += input[i];
  }
  DeviceArray<T> in(backend, input);
  DeviceArray<T> out(backend, n);
  exclusive_scan(backend, in.data(), in_place ? in.data() : out.data(), n);
  const auto result = (in_place ? in : out).to_host();
  for (std::size_t i = 0; i < n; ++i) {
    if constexpr (std::is_floating_point_v<T>)
      ASSERT_NEAR(result[i], expected[i],
                  1e-9 * (1 + std::abs(expected[i])) * (sizeof(T) == 4 ? 1e4 : 1))
          << "n=" << n << " i=" << i;
    else
      ASSERT_EQ(result[i], expected[i]) << "n=" << n << " i=" << i;
  }
}

TEST_P(Primitives, ExclusiveScanMatchesSerialSum) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  for (std::size_t n : sizes) {
    for (bool in_place : {false, true}) {
      check_scan<std::int32_t>(b, n, in_place);
      check_scan<std::uint32_t>(b, n, in_place);
      check_scan<std::int64_t>(b, n, in_place);
      check_scan<std::uint64_t>(b, n, in_place);
      check_scan<double>(b, n, in_place);
    }
  }
}

template <class T>
void check_reductions(const Backend& backend, std::size_t n, T lo, T hi) {
  const auto input = random_values<T>(n, 99 + n, lo, hi);
  DeviceArray<T> data(backend, input);
  // Serial answers; the sum of doubles in long double so the reference is the more exact one.
  long double exact_sum = 0;
  for (T v : input) exact_sum += v;
  const T sum = reduce_sum(backend, data.data(), n);
  if constexpr (std::is_floating_point_v<T>) {
    long double magnitude = 0;
    for (T v : input) magnitude += std::abs(v);
    const double epsilon = std::numeric_limits<T>::epsilon();
    EXPECT_NEAR(double(sum), double(exact_sum),
                2 * epsilon * std::sqrt(double(n) + 1) * double(magnitude) + 1e-300)
        << "n=" << n;
  } else {
    EXPECT_EQ(sum, T(exact_sum)) << "n=" << n;
  }
  if (n == 0) {
    EXPECT_THROW(reduce_min(backend, data.data(), n), InternalError);
    EXPECT_THROW(reduce_max(backend, data.data(), n), InternalError);
    return;
  }
  EXPECT_EQ(reduce_min(backend, data.data(), n), *std::min_element(input.begin(), input.end()))
      << "n=" << n;
  EXPECT_EQ(reduce_max(backend, data.data(), n), *std::max_element(input.begin(), input.end()))
      << "n=" << n;
  // The same max left in the backend's memory (at an offset, beside a value it must not touch).
  DeviceArray<T> on_device(backend, 2);
  const T sentinel = lo;  // the lower bound of the draws
  on_device.copy_from_host(std::span<const T>(std::vector<T>{sentinel, sentinel}));
  reduce_max_on_device(backend, data.data(), n, on_device.data() + 1);
  const std::vector<T> back = on_device.to_host();
  EXPECT_EQ(back[1], *std::max_element(input.begin(), input.end())) << "n=" << n;
  EXPECT_EQ(back[0], sentinel) << "n=" << n;
}

TEST_P(Primitives, ReductionsMatchSerialAnswer) {
  COSIM_SKIP_WITHOUT_GPU();
  const Backend b = backend();
  for (std::size_t n : sizes) {
    check_reductions<double>(b, n, -1e3, 1e3);
    check_reductions<float>(b, n, -1.0f, 1.0f);
    check_reductions<std::int32_t>(b, n, -1000, 1000);
    check_reductions<std::uint32_t>(b, n, 0u, 1000u);
    check_reductions<std::int64_t>(b, n, -(std::int64_t(1) << 40), std::int64_t(1) << 40);
    check_reductions<std::uint64_t>(b, n, 0, std::uint64_t(1) << 40);
  }
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(Primitives);

}  // namespace
}  // namespace cosim
