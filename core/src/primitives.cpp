// Sort by key, exclusive scan and reductions: CUB on CUDA, the same algorithms with OpenMP on the
// CPU.
#include "cosim/core/primitives.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <limits>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/host_device.hpp"

#if COSIM_DEVICE_COMPILE
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_reduce.cuh>
#include <cub/device/device_scan.cuh>

#include "cosim/core/cuda_check.hpp"
#endif

namespace cosim {

namespace {

void check_key_bits(int key_bits, int max_bits) {
  if (key_bits < 1 || key_bits > max_bits)
    throw InternalError("sort_by_key: key_bits " + std::to_string(key_bits) + " outside 1.." +
                        std::to_string(max_bits));
}

// LSD radix sort with 8-bit digits: stable, like CUB's. Each pass: every thread counts the
// digits of its chunk, the (digit, thread) counts are scanned in that order, and every thread
// scatters its chunk to its own slots, so equal keys keep their order.
template <class Key, class Value>
void cpu_radix_sort(Key* keys, Value* values, std::size_t n, int key_bits) {
  std::vector<Key> key_buffer(n);
  std::vector<Value> value_buffer(n);
  Key* key_in = keys;
  Value* value_in = values;
  Key* key_out = key_buffer.data();
  Value* value_out = value_buffer.data();
  const int threads = std::max(1, std::min<int>(omp_get_max_threads(), int(n / 65536) + 1));
  const std::size_t chunk = (n + threads - 1) / threads;
  std::vector<std::array<std::size_t, 256>> offsets(threads);
  const int passes = (key_bits + 7) / 8;
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = 8 * pass;
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      const std::size_t begin = std::min(n, t * chunk), end = std::min(n, begin + chunk);
      auto& count = offsets[t];
      count.fill(0);
      for (std::size_t i = begin; i < end; ++i) ++count[(key_in[i] >> shift) & 0xff];
#pragma omp barrier
#pragma omp single
      {
        std::size_t running = 0;
        for (int digit = 0; digit < 256; ++digit)
          for (int u = 0; u < threads; ++u) {
            const std::size_t c = offsets[u][digit];
            offsets[u][digit] = running;
            running += c;
          }
      }
      for (std::size_t i = begin; i < end; ++i) {
        const std::size_t slot = count[(key_in[i] >> shift) & 0xff]++;
        key_out[slot] = key_in[i];
        value_out[slot] = value_in[i];
      }
    }
    std::swap(key_in, key_out);
    std::swap(value_in, value_out);
  }
  if (key_in != keys) {
    std::copy(key_in, key_in + n, keys);
    std::copy(value_in, value_in + n, values);
  }
}

// Blocked scan: each thread sums its chunk, the chunk sums are scanned, then each chunk is written.
template <class T>
void cpu_exclusive_scan(const T* in, T* out, std::size_t n) {
  const int threads = std::max(1, std::min<int>(omp_get_max_threads(), int(n / 4096) + 1));
  std::vector<T> chunk_start(threads + 1, T(0));
  const std::size_t chunk = (n + threads - 1) / threads;
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const std::size_t begin = std::min(n, t * chunk), end = std::min(n, begin + chunk);
    T sum = T(0);
    for (std::size_t i = begin; i < end; ++i) sum += in[i];
    chunk_start[t + 1] = sum;
#pragma omp barrier
#pragma omp single
    for (int c = 0; c < threads; ++c) chunk_start[c + 1] += chunk_start[c];
    T running = chunk_start[t];
    for (std::size_t i = begin; i < end; ++i) {
      const T value = in[i];
      out[i] = running;
      running += value;
    }
  }
}

#if COSIM_DEVICE_COMPILE
cudaStream_t stream_of(const Backend& backend) {
  return static_cast<cudaStream_t>(backend.stream());
}

// Runs a CUB call twice (size query, then the work) with stream-ordered scratch memory.
template <class Call>
void run_cub(const Backend& backend, Call call) {
  std::size_t scratch_bytes = 0;
  COSIM_CUDA_CHECK(call(nullptr, scratch_bytes));
  void* scratch = nullptr;
  COSIM_CUDA_CHECK(
      cudaMallocAsync(&scratch, std::max<std::size_t>(scratch_bytes, 1), stream_of(backend)));
  const cudaError_t status = call(scratch, scratch_bytes);
  COSIM_CUDA_CHECK(cudaFreeAsync(scratch, stream_of(backend)));
  COSIM_CUDA_CHECK(status);
}

template <class T>
T copy_scalar_to_host(const Backend& backend, const T* device_value) {
  T host_value{};
  COSIM_CUDA_CHECK(cudaMemcpyAsync(&host_value, device_value, sizeof(T), cudaMemcpyDeviceToHost,
                                   stream_of(backend)));
  COSIM_CUDA_CHECK(cudaStreamSynchronize(stream_of(backend)));
  return host_value;
}

template <class T, class Reduce>
T cuda_reduce(const Backend& backend, const T* in, std::size_t n, Reduce reduce) {
  T* result = nullptr;
  COSIM_CUDA_CHECK(cudaMallocAsync(&result, sizeof(T), stream_of(backend)));
  run_cub(backend, [&](void* scratch, std::size_t& bytes) {
    return reduce(scratch, bytes, in, result, n, stream_of(backend));
  });
  const T value = copy_scalar_to_host(backend, result);
  COSIM_CUDA_CHECK(cudaFreeAsync(result, stream_of(backend)));
  return value;
}
#endif

void require_cuda_compiled(const Backend& backend, const char* what) {
  if (backend.is_cuda() && !COSIM_DEVICE_COMPILE)
    throw InternalError(std::string(what) + ": CUDA backend in a build without CUDA");
}

}  // namespace

template <class Key, class Value>
void sort_by_key(const Backend& backend, Key* keys, Value* values, std::size_t n, int key_bits) {
  check_key_bits(key_bits, int(sizeof(Key) * 8));
  if (n < 2) return;
  require_cuda_compiled(backend, "sort_by_key");
#if COSIM_DEVICE_COMPILE
  if (backend.is_cuda()) {
    Key* keys_sorted = nullptr;
    Value* values_sorted = nullptr;
    COSIM_CUDA_CHECK(cudaMallocAsync(&keys_sorted, n * sizeof(Key), stream_of(backend)));
    COSIM_CUDA_CHECK(cudaMallocAsync(&values_sorted, n * sizeof(Value), stream_of(backend)));
    run_cub(backend, [&](void* scratch, std::size_t& bytes) {
      return cub::DeviceRadixSort::SortPairs(scratch, bytes, keys, keys_sorted, values,
                                             values_sorted, n, 0, key_bits, stream_of(backend));
    });
    COSIM_CUDA_CHECK(cudaMemcpyAsync(keys, keys_sorted, n * sizeof(Key), cudaMemcpyDeviceToDevice,
                                     stream_of(backend)));
    COSIM_CUDA_CHECK(cudaMemcpyAsync(values, values_sorted, n * sizeof(Value),
                                     cudaMemcpyDeviceToDevice, stream_of(backend)));
    COSIM_CUDA_CHECK(cudaFreeAsync(keys_sorted, stream_of(backend)));
    COSIM_CUDA_CHECK(cudaFreeAsync(values_sorted, stream_of(backend)));
    return;
  }
#endif
  cpu_radix_sort(keys, values, n, key_bits);
}

template <class T>
void exclusive_scan(const Backend& backend, const T* in, T* out, std::size_t n) {
  if (n == 0) return;
  require_cuda_compiled(backend, "exclusive_scan");
#if COSIM_DEVICE_COMPILE
  if (backend.is_cuda()) {
    // CUB's out-of-place scan must not alias: scan from a copy when in == out.
    T* input_copy = nullptr;
    if (in == out) {
      COSIM_CUDA_CHECK(cudaMallocAsync(&input_copy, n * sizeof(T), stream_of(backend)));
      COSIM_CUDA_CHECK(cudaMemcpyAsync(input_copy, in, n * sizeof(T), cudaMemcpyDeviceToDevice,
                                       stream_of(backend)));
    }
    const T* source = input_copy ? input_copy : in;
    run_cub(backend, [&](void* scratch, std::size_t& bytes) {
      return cub::DeviceScan::ExclusiveSum(scratch, bytes, source, out, n, stream_of(backend));
    });
    if (input_copy) COSIM_CUDA_CHECK(cudaFreeAsync(input_copy, stream_of(backend)));
    return;
  }
#endif
  cpu_exclusive_scan(in, out, n);
}

template <class T>
T reduce_sum(const Backend& backend, const T* in, std::size_t n) {
  if (n == 0) return T(0);
  require_cuda_compiled(backend, "reduce_sum");
#if COSIM_DEVICE_COMPILE
  if (backend.is_cuda())
    return cuda_reduce(backend, in, n,
                       [](void* s, std::size_t& b, const T* i, T* o, std::size_t c,
                          cudaStream_t st) { return cub::DeviceReduce::Sum(s, b, i, o, c, st); });
#endif
  T sum = T(0);
#pragma omp parallel for reduction(+ : sum) schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) sum += in[i];
  return sum;
}

template <class T>
T reduce_min(const Backend& backend, const T* in, std::size_t n) {
  if (n == 0) throw InternalError("reduce_min of an empty array");
  require_cuda_compiled(backend, "reduce_min");
#if COSIM_DEVICE_COMPILE
  if (backend.is_cuda())
    return cuda_reduce(backend, in, n,
                       [](void* s, std::size_t& b, const T* i, T* o, std::size_t c,
                          cudaStream_t st) { return cub::DeviceReduce::Min(s, b, i, o, c, st); });
#endif
  T result = std::numeric_limits<T>::max();
  if constexpr (std::numeric_limits<T>::has_infinity) result = std::numeric_limits<T>::infinity();
#pragma omp parallel for reduction(min : result) schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) result = std::min(result, in[i]);
  return result;
}

template <class T>
T reduce_max(const Backend& backend, const T* in, std::size_t n) {
  if (n == 0) throw InternalError("reduce_max of an empty array");
  require_cuda_compiled(backend, "reduce_max");
#if COSIM_DEVICE_COMPILE
  if (backend.is_cuda())
    return cuda_reduce(backend, in, n,
                       [](void* s, std::size_t& b, const T* i, T* o, std::size_t c,
                          cudaStream_t st) { return cub::DeviceReduce::Max(s, b, i, o, c, st); });
#endif
  T result = std::numeric_limits<T>::lowest();
  if constexpr (std::numeric_limits<T>::has_infinity) result = -std::numeric_limits<T>::infinity();
#pragma omp parallel for reduction(max : result) schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) result = std::max(result, in[i]);
  return result;
}

template <class T>
void reduce_max_on_device(const Backend& backend, const T* in, std::size_t n, T* out) {
  if (n == 0) throw InternalError("reduce_max_on_device of an empty array");
  require_cuda_compiled(backend, "reduce_max_on_device");
#if COSIM_DEVICE_COMPILE
  if (backend.is_cuda()) {
    run_cub(backend, [&](void* scratch, std::size_t& bytes) {
      return cub::DeviceReduce::Max(scratch, bytes, in, out, n, stream_of(backend));
    });
    return;
  }
#endif
  *out = reduce_max(backend, in, n);
}

#define COSIM_INSTANTIATE_SORT(Key, Value) \
  template void sort_by_key<Key, Value>(const Backend&, Key*, Value*, std::size_t, int);
COSIM_INSTANTIATE_SORT(std::uint32_t, std::uint32_t)
COSIM_INSTANTIATE_SORT(std::uint32_t, std::uint64_t)
COSIM_INSTANTIATE_SORT(std::uint64_t, std::uint32_t)
COSIM_INSTANTIATE_SORT(std::uint64_t, std::uint64_t)

#define COSIM_INSTANTIATE_ARITHMETIC(T)                                       \
  template void exclusive_scan<T>(const Backend&, const T*, T*, std::size_t); \
  template T reduce_sum<T>(const Backend&, const T*, std::size_t);            \
  template T reduce_min<T>(const Backend&, const T*, std::size_t);            \
  template T reduce_max<T>(const Backend&, const T*, std::size_t);            \
  template void reduce_max_on_device<T>(const Backend&, const T*, std::size_t, T*);
COSIM_INSTANTIATE_ARITHMETIC(std::int32_t)
COSIM_INSTANTIATE_ARITHMETIC(std::uint32_t)
COSIM_INSTANTIATE_ARITHMETIC(std::int64_t)
COSIM_INSTANTIATE_ARITHMETIC(std::uint64_t)
COSIM_INSTANTIATE_ARITHMETIC(float)
COSIM_INSTANTIATE_ARITHMETIC(double)

}  // namespace cosim
