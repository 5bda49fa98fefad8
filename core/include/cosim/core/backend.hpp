// The execution backend (CPU with OpenMP, or one CUDA device with its stream), chosen at run time.
#pragma once

#include <memory>
#include <string>
#include <string_view>

namespace cosim {

enum class BackendKind { cpu, cuda };

// True when this build contains the CUDA backend.
bool cuda_compiled() noexcept;
// Number of usable CUDA devices (0 in a CPU-only build or when no driver/GPU is present).
int cuda_device_count() noexcept;

// A handle to a backend: cheap to copy; the CUDA stream lives as long as any copy.
class Backend {
 public:
  // The CPU backend (OpenMP).
  static Backend cpu();
  // CUDA device `device` (throws cosim::InputError when there is no such device or no CUDA build).
  static Backend cuda(int device = 0);

  BackendKind kind() const noexcept { return kind_; }
  bool is_cuda() const noexcept { return kind_ == BackendKind::cuda; }
  int device() const noexcept { return device_; }
  // "cpu (OpenMP, 2 threads)" or "cuda:0 (NVIDIA H100 80GB HBM3)".
  const std::string& description() const noexcept { return description_; }
  // The device's product name ("NVIDIA H100 80GB HBM3"), or the CPU's model name.
  const std::string& device_name() const noexcept { return device_name_; }
  // The CUDA stream (a cudaStream_t) all work of this backend goes to; nullptr on the CPU.
  void* stream() const noexcept;
  // Waits until all queued work on this backend has finished (no-op on the CPU).
  void synchronize() const;

 private:
  struct StreamHolder;
  BackendKind kind_ = BackendKind::cpu;
  int device_ = -1;
  std::string description_;
  std::string device_name_;
  std::shared_ptr<StreamHolder> stream_;
};

// Parses "cpu", "cuda" or "auto" (throws cosim::InputError naming the allowed values).
// auto = CUDA when the build has it and a GPU is present, else CPU. `device` picks the GPU.
// The choice and the reason are logged.
Backend select_backend(std::string_view request, int device = 0);

const char* to_string(BackendKind kind) noexcept;

}  // namespace cosim
