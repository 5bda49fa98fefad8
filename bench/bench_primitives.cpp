// Times the host/device layer's primitives (sort by key, exclusive scan, sum) on CPU and CUDA.
// usage: bench_primitives [--repeat N]   prints one line per (primitive, size, backend).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/primitives.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// Median of `repeat` timings of `work` in microseconds; `reset` restores the input (untimed).
template <class Reset, class Work>
double median_us(const cosim::Backend& backend, int repeat, Reset reset, Work work) {
  std::vector<double> times;
  for (int r = 0; r < repeat + 1; ++r) {
    reset();
    backend.synchronize();
    const auto start = Clock::now();
    work();
    backend.synchronize();
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
    if (r > 0) times.push_back(us);  // the first run warms up (allocations, code loading)
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

void run(const cosim::Backend& backend, std::size_t n, int repeat) {
  std::mt19937 rng(42);
  std::vector<std::uint32_t> keys_host(n), values_host(n);
  for (std::size_t i = 0; i < n; ++i) {
    keys_host[i] = rng() & ((1u << 24) - 1);  // 24-bit cell keys, as the neighbour search uses
    values_host[i] = std::uint32_t(i);
  }
  cosim::DeviceArray<std::uint32_t> keys(backend, keys_host), values(backend, values_host);
  cosim::DeviceArray<std::uint32_t> scan_out(backend, n);
  std::vector<double> doubles_host(n, 1.0);
  cosim::DeviceArray<double> doubles(backend, doubles_host);

  const double sort_us = median_us(
      backend, repeat, [&] { keys.copy_from_host(keys_host); values.copy_from_host(values_host); },
      [&] { cosim::sort_by_key(backend, keys.data(), values.data(), n, 24); });
  const double scan_us = median_us(backend, repeat, [] {}, [&] {
    cosim::exclusive_scan(backend, values.data(), scan_out.data(), n);
  });
  double sum = 0;
  const double sum_us = median_us(backend, repeat, [] {}, [&] {
    sum = cosim::reduce_sum(backend, doubles.data(), n);
  });
  if (sum != double(n)) std::fprintf(stderr, "warning: sum %g != %zu\n", sum, n);
  std::printf("%-10s %10zu  sort_by_key(u32 24-bit,u32) %10.1f us  exclusive_scan(u32) %9.1f us  "
              "reduce_sum(f64) %9.1f us  [%s]\n",
              cosim::to_string(backend.kind()), n, sort_us, scan_us, sum_us,
              backend.device_name().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  cosim::setup_logging("bench_primitives", "warn");
  return cosim::run_guarded("bench_primitives", [&] {
    int repeat = 11;
    for (int i = 1; i < argc; ++i)
      if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    std::vector<cosim::Backend> backends = {cosim::Backend::cpu()};
    if (cosim::cuda_compiled() && cosim::cuda_device_count() > 0) backends.push_back(cosim::Backend::cuda(0));
    else std::printf("(no CUDA device: CPU only)\n");
    std::printf("median of %d runs; times in microseconds\n", repeat);
    for (const auto& backend : backends)
      for (std::size_t n : {std::size_t(1000000), std::size_t(10000000)}) run(backend, n, repeat);
    return 0;
  });
}
