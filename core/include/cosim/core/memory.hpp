// Raw memory on a backend: allocation and explicit, checked copies between host and backend.
#pragma once

#include <cstddef>

#include "cosim/core/backend.hpp"

namespace cosim {

// Where a pointer lives, for copies.
enum class MemorySpace { host, device };

MemorySpace memory_space(const Backend& backend) noexcept;

// Allocates `bytes` on the backend (64-byte aligned on the host); never returns null for bytes > 0.
void* allocate_bytes(const Backend& backend, std::size_t bytes);
void free_bytes(const Backend& backend, void* pointer) noexcept;

// Copies `bytes` between spaces; synchronous with respect to the backend's stream.
void copy_bytes(void* destination, MemorySpace destination_space, const void* source,
                MemorySpace source_space, std::size_t bytes, const Backend& backend);

// Sets `bytes` bytes to zero.
void zero_bytes(void* destination, std::size_t bytes, const Backend& backend);

}  // namespace cosim
