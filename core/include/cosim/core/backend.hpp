// The execution backend (CPU with OpenMP, or one CUDA device with its stream), chosen at run time.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cosim {

enum class BackendKind { cpu, cuda };

// The scheduling priority of a CUDA backend's stream: when both streams have blocks waiting, the
// GPU starts a high-priority stream's first (running blocks are never preempted). A side stream
// whose short kernel runs beside a long one on the main stream needs it, else its blocks wait
// behind all of the long kernel's (docs/host_device_layer.md).
enum class StreamPriority { normal, high };

// True when this build contains the CUDA backend.
bool cuda_compiled() noexcept;
// Number of usable CUDA devices (0 in a CPU-only build or when no driver/GPU is present).
// CUDA_VISIBLE_DEVICES applies: these are the visible devices, numbered 0.. as CUDA numbers them.
int cuda_device_count() noexcept;

// One visible CUDA device, as CUDA numbers it in this process.
struct CudaDeviceInfo {
  int index = 0;            // the number --device takes
  std::string name;         // "NVIDIA H100 80GB HBM3"
  std::string pci_bus_id;   // "0000:19:00.0": names the card whatever CUDA_VISIBLE_DEVICES says
  double memory_bytes = 0;  // global memory [B]
};
// The visible CUDA devices (empty in a CPU-only build or without a driver/GPU).
std::vector<CudaDeviceInfo> cuda_devices();

// The value of an environment variable as this process sees it (nothing when unset), e.g.
// CUDA_VISIBLE_DEVICES, which the device numbers depend on.
std::optional<std::string> environment_value(const char* name);

// The visible CUDA devices as lines for a person (what --list-devices prints), starting with
// "cuda devices visible: N (CUDA_VISIBLE_DEVICES ...)", then "device I: name, PCI id, memory".
std::string describe_cuda_devices();

// A handle to a backend: cheap to copy; the CUDA stream lives as long as any copy.
class Backend {
 public:
  // The CPU backend (OpenMP).
  static Backend cpu();
  // CUDA device `device` among the visible ones (throws cosim::InputError naming the device, the
  // number visible and CUDA_VISIBLE_DEVICES when there is no such device, or no CUDA build).
  static Backend cuda(int device = 0, StreamPriority priority = StreamPriority::normal);

  BackendKind kind() const noexcept { return kind_; }
  bool is_cuda() const noexcept { return kind_ == BackendKind::cuda; }
  int device() const noexcept { return device_; }
  // "cpu (OpenMP, 2 threads)" or "cuda:0 (NVIDIA H100 80GB HBM3, sm_90, PCI 0000:19:00.0)".
  const std::string& description() const noexcept { return description_; }
  // The device's product name ("NVIDIA H100 80GB HBM3"), or the CPU's model name.
  const std::string& device_name() const noexcept { return device_name_; }
  // The card's PCI bus id ("0000:19:00.0"); empty on the CPU.
  const std::string& pci_bus_id() const noexcept { return pci_bus_id_; }
  // The device number the command line asked for (select_backend's `device`), also when the
  // backend ended up on the CPU and ignored it; -1 for a backend made without select_backend.
  int requested_device() const noexcept { return requested_device_; }
  // The CUDA stream (a cudaStream_t) all work of this backend goes to; nullptr on the CPU.
  void* stream() const noexcept;
  // Waits until all queued work on this backend has finished (no-op on the CPU).
  void synchronize() const;

 private:
  friend Backend select_backend(std::string_view request, int device);
  struct StreamHolder;
  BackendKind kind_ = BackendKind::cpu;
  int device_ = -1;
  int requested_device_ = -1;
  std::string description_;
  std::string device_name_;
  std::string pci_bus_id_;
  std::shared_ptr<StreamHolder> stream_;
};

// Parses "cpu", "cuda" or "auto" (throws cosim::InputError naming the allowed values).
// auto = CUDA when the build has it and a GPU is present, else CPU. `device` picks the GPU among
// the visible ones (a device that does not exist: InputError, exit code 2); on the CPU it is
// ignored, with a log line when it is not 0. The choice and the reason are logged.
Backend select_backend(std::string_view request, int device = 0);

const char* to_string(BackendKind kind) noexcept;

}  // namespace cosim
