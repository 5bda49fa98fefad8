// An array that owns its memory on one backend, with explicit, size-checked copies to and from the
// host.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/memory.hpp"

namespace cosim {

template <class T>
class DeviceArray {
  static_assert(std::is_trivially_copyable_v<T>, "DeviceArray holds trivially copyable types");

 public:
  DeviceArray() = default;
  DeviceArray(const Backend& backend, std::size_t size) : backend_(backend), size_(size) {
    if (size_ > 0) data_ = static_cast<T*>(allocate_bytes(backend_, size_ * sizeof(T)));
  }
  DeviceArray(const Backend& backend, std::span<const T> host) : DeviceArray(backend, host.size()) {
    copy_from_host(host);
  }
  ~DeviceArray() { release(); }

  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;
  DeviceArray(DeviceArray&& other) noexcept { swap(other); }
  DeviceArray& operator=(DeviceArray&& other) noexcept {
    if (this != &other) {
      release();
      swap(other);
    }
    return *this;
  }

  T* data() noexcept { return data_; }
  const T* data() const noexcept { return data_; }
  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  const Backend& backend() const noexcept { return backend_; }

  // Copies host data in; its size must equal size().
  void copy_from_host(std::span<const T> host) {
    check_size(host.size(), "copy_from_host");
    copy_bytes(data_, memory_space(backend_), host.data(), MemorySpace::host, bytes(), backend_);
  }
  // Copies this array out to host memory of the same size.
  void copy_to_host(std::span<T> host) const {
    check_size(host.size(), "copy_to_host");
    copy_bytes(host.data(), MemorySpace::host, data_, memory_space(backend_), bytes(), backend_);
  }
  std::vector<T> to_host() const {
    std::vector<T> host(size_);
    copy_to_host(host);
    return host;
  }
  // Copies another array of the same size on the same backend.
  void copy_from(const DeviceArray& other) {
    check_size(other.size(), "copy_from");
    copy_bytes(data_, memory_space(backend_), other.data_, memory_space(other.backend_), bytes(),
               backend_);
  }
  void set_zero() {
    if (size_ > 0) zero_bytes(data_, bytes(), backend_);
  }

 private:
  std::size_t bytes() const noexcept { return size_ * sizeof(T); }
  void check_size(std::size_t other, const char* operation) const {
    if (other != size_)
      throw InternalError(std::string("DeviceArray::") + operation + ": size mismatch, array has " +
                          std::to_string(size_) + " elements, other side " + std::to_string(other));
  }
  void release() noexcept {
    if (data_) free_bytes(backend_, data_);
    data_ = nullptr;
    size_ = 0;
  }
  void swap(DeviceArray& other) noexcept {
    std::swap(backend_, other.backend_);
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
  }

  Backend backend_ = Backend::cpu();
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace cosim
