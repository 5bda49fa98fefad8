// Backend selection and the CUDA stream and device query behind a Backend handle.
#include "cosim/core/backend.hpp"

#include <omp.h>
#include <spdlog/spdlog.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "cosim/core/cuda_check.hpp"
#include "cosim/core/errors.hpp"

#if defined(COSIM_HAVE_CUDA)
#include <cuda_runtime_api.h>
#endif

namespace cosim {

#if defined(COSIM_HAVE_CUDA)
namespace detail {
void throw_cuda_error(cudaError_t status, const char* expression, const char* file, int line) {
  throw InternalError(std::string("CUDA error ") + cudaGetErrorName(status) + " (" +
                      cudaGetErrorString(status) + ") in " + expression + " at " + file + ":" +
                      std::to_string(line));
}
}  // namespace detail
#endif

struct Backend::StreamHolder {
#if defined(COSIM_HAVE_CUDA)
  cudaStream_t stream = nullptr;
  int device = 0;
  ~StreamHolder() {
    if (stream) {
      cudaSetDevice(device);
      cudaStreamDestroy(stream);
    }
  }
#endif
};

bool cuda_compiled() noexcept {
#if defined(COSIM_HAVE_CUDA)
  return true;
#else
  return false;
#endif
}

int cuda_device_count() noexcept {
#if defined(COSIM_HAVE_CUDA)
  int count = 0;
  if (cudaGetDeviceCount(&count) != cudaSuccess) {
    cudaGetLastError();  // clear the sticky "no driver" error
    return 0;
  }
  return count;
#else
  return 0;
#endif
}

std::optional<std::string> environment_value(const char* name) {
  const char* value = std::getenv(name);
  if (!value) return std::nullopt;
  return std::string(value);
}

std::vector<CudaDeviceInfo> cuda_devices() {
  std::vector<CudaDeviceInfo> devices;
#if defined(COSIM_HAVE_CUDA)
  const int count = cuda_device_count();
  for (int index = 0; index < count; ++index) {
    cudaDeviceProp properties{};
    COSIM_CUDA_CHECK(cudaGetDeviceProperties(&properties, index));
    char bus_id[32] = {};
    COSIM_CUDA_CHECK(cudaDeviceGetPCIBusId(bus_id, sizeof bus_id, index));
    devices.push_back({index, properties.name, bus_id, double(properties.totalGlobalMem)});
  }
#endif
  return devices;
}

namespace {
// "CUDA_VISIBLE_DEVICES=1,0" or "CUDA_VISIBLE_DEVICES unset": the device numbers depend on it.
std::string visible_devices_note() {
  const auto visible = environment_value("CUDA_VISIBLE_DEVICES");
  return visible ? "CUDA_VISIBLE_DEVICES=" + *visible : std::string("CUDA_VISIBLE_DEVICES unset");
}

}  // namespace

std::string describe_cuda_devices() {
  const std::vector<CudaDeviceInfo> devices = cuda_devices();
  std::string text = "cuda devices visible: " + std::to_string(devices.size()) + " (" +
                     visible_devices_note() +
                     (cuda_compiled() ? "" : "; this build has no CUDA backend") + ")\n";
  for (const CudaDeviceInfo& device : devices) {
    char memory[32];
    std::snprintf(memory, sizeof memory, "%.1f GiB", device.memory_bytes / (1024.0 * 1024 * 1024));
    text += "device " + std::to_string(device.index) + ": " + device.name + ", PCI " +
            device.pci_bus_id + ", " + memory + "\n";
  }
  return text;
}

namespace {
std::string cpu_model_name() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos && colon + 2 <= line.size()) return line.substr(colon + 2);
    }
  }
  return "unknown CPU";
}
}  // namespace

Backend Backend::cpu() {
  Backend backend;
  backend.kind_ = BackendKind::cpu;
  backend.device_ = -1;
  static const std::string name = cpu_model_name();
  backend.device_name_ = name;
  backend.description_ = "cpu (OpenMP, " + std::to_string(omp_get_max_threads()) + " threads)";
  return backend;
}

Backend Backend::cuda(int device, StreamPriority priority) {
#if defined(COSIM_HAVE_CUDA)
  const int count = cuda_device_count();
  if (count == 0)
    throw InputError("backend cuda requested (device " + std::to_string(device) +
                     "), but no CUDA device is visible (" + visible_devices_note() + ")");
  if (device < 0 || device >= count)
    throw InputError("CUDA device " + std::to_string(device) + " requested, but " +
                     std::to_string(count) + " device(s) are visible, numbered 0.." +
                     std::to_string(count - 1) + " (" + visible_devices_note() + ")");
  COSIM_CUDA_CHECK(cudaSetDevice(device));
  cudaDeviceProp properties{};
  COSIM_CUDA_CHECK(cudaGetDeviceProperties(&properties, device));
  char bus_id[32] = {};
  COSIM_CUDA_CHECK(cudaDeviceGetPCIBusId(bus_id, sizeof bus_id, device));
  Backend backend;
  backend.kind_ = BackendKind::cuda;
  backend.device_ = device;
  backend.device_name_ = properties.name;
  backend.pci_bus_id_ = bus_id;
  backend.description_ = "cuda:" + std::to_string(device) + " (" + properties.name + ", sm_" +
                         std::to_string(properties.major) + std::to_string(properties.minor) +
                         ", PCI " + bus_id + ")";
  backend.stream_ = std::make_shared<StreamHolder>();
  backend.stream_->device = device;
  int least_priority = 0, greatest_priority = 0;  // the greatest is the smallest number
  COSIM_CUDA_CHECK(cudaDeviceGetStreamPriorityRange(&least_priority, &greatest_priority));
  COSIM_CUDA_CHECK(cudaStreamCreateWithPriority(
      &backend.stream_->stream, cudaStreamNonBlocking,
      priority == StreamPriority::high ? greatest_priority : least_priority));
  // Keep freed stream-ordered memory in the pool: with the default threshold (0) every
  // synchronisation hands it back to the driver, and the next cudaMallocAsync costs ~100 us.
  cudaMemPool_t pool = nullptr;
  COSIM_CUDA_CHECK(cudaDeviceGetDefaultMemPool(&pool, device));
  std::uint64_t keep_all = ~std::uint64_t(0);
  COSIM_CUDA_CHECK(cudaMemPoolSetAttribute(pool, cudaMemPoolAttrReleaseThreshold, &keep_all));
  return backend;
#else
  throw InputError("backend cuda requested (device " + std::to_string(device) +
                   "), but this build has no CUDA backend (configure with nvcc present, or use "
                   "--backend cpu)");
#endif
}

void* Backend::stream() const noexcept {
#if defined(COSIM_HAVE_CUDA)
  return stream_ ? static_cast<void*>(stream_->stream) : nullptr;
#else
  return nullptr;
#endif
}

void Backend::synchronize() const {
#if defined(COSIM_HAVE_CUDA)
  if (is_cuda()) COSIM_CUDA_CHECK(cudaStreamSynchronize(stream_->stream));
#endif
}

const char* to_string(BackendKind kind) noexcept {
  return kind == BackendKind::cuda ? "cuda" : "cpu";
}

namespace {
// The CPU backend chosen by select_backend: a device number other than 0 is ignored, said so.
Backend cpu_ignoring_device(int device, const char* reason) {
  Backend backend = Backend::cpu();
  spdlog::info("backend: {} ({})", backend.description(), reason);
  if (device != 0) spdlog::info("--device {} ignored: the backend is the CPU", device);
  return backend;
}
}  // namespace

Backend select_backend(std::string_view request, int device) {
  Backend backend;
  if (request == "cpu") {
    backend = cpu_ignoring_device(device, "requested cpu");
  } else if (request == "cuda") {
    backend = Backend::cuda(device);
    spdlog::info("backend: {} (requested cuda)", backend.description());
  } else if (request == "auto") {
    if (!cuda_compiled())
      backend = cpu_ignoring_device(device, "auto: this build has no CUDA backend");
    else if (cuda_device_count() == 0)
      backend = cpu_ignoring_device(device, "auto: no CUDA device found");
    else {
      backend = Backend::cuda(device);
      spdlog::info("backend: {} (auto: CUDA device found)", backend.description());
    }
  } else {
    throw InputError("unknown backend '" + std::string(request) +
                     "': allowed values are cpu, cuda, auto");
  }
  backend.requested_device_ = device;
  return backend;
}

}  // namespace cosim
