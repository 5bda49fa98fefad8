// Parallel primitives on both backends: sort by key, exclusive scan, reductions (sum, min, max).
// CUDA uses CUB; the CPU uses the same algorithms (LSD radix sort, blocked scan) with OpenMP.
// All pointers are in the backend's memory space; results of reductions come back to the host.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"

namespace cosim {

// Stable sort of (keys, values) pairs by key, in place. Keys: uint32_t or uint64_t; values:
// uint32_t or uint64_t. `key_bits` limits the sort to the low bits (all bits by default); keys
// must fit in them.
template <class Key, class Value>
void sort_by_key(const Backend& backend, Key* keys, Value* values, std::size_t n,
                 int key_bits = int(sizeof(Key) * 8));

// out[i] = sum of in[0..i-1], out[0] = 0; in and out may be the same array. int32, uint32,
// int64, uint64, float, double.
template <class T>
void exclusive_scan(const Backend& backend, const T* in, T* out, std::size_t n);

// Sum, min and max of n values; sum of none is 0, min/max of none throw cosim::InternalError.
template <class T>
T reduce_sum(const Backend& backend, const T* in, std::size_t n);
template <class T>
T reduce_min(const Backend& backend, const T* in, std::size_t n);
template <class T>
T reduce_max(const Backend& backend, const T* in, std::size_t n);
// The max of n values written to *out, in the backend's memory, without waiting for it (a caller
// that needs several results reads them back in one copy: one synchronisation, not one each).
template <class T>
void reduce_max_on_device(const Backend& backend, const T* in, std::size_t n, T* out);

}  // namespace cosim
