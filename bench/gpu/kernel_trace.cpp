// A kernel timeline for any CUDA program of the project, without changing it: loaded by the CUDA
// driver (CUDA_INJECTION64_PATH=libcosim_kernel_trace.so), it records every kernel's start and end
// on the GPU (CUPTI activity API) and writes them at exit to COSIM_KERNEL_TRACE (default
// kernel_trace.csv; "{pid}" in it becomes the process id): start_ns, end_ns (GPU clock, ns),
// stream, grid threads, name (demangled). bench/gpu/kernel_timeline.py turns a trace into per-step
// gaps; docs/benchmarks.md has its use.
#include <cupti.h>
#include <cxxabi.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

namespace {

struct KernelRecord {
  std::uint64_t start, end;
  std::uint32_t stream;
  std::uint64_t threads;
  std::string name;
};

std::mutex records_mutex;
std::vector<KernelRecord> records;
constexpr std::size_t buffer_bytes = 8u << 20;

void CUPTIAPI buffer_requested(std::uint8_t** buffer, std::size_t* size, std::size_t* max_records) {
  *buffer = static_cast<std::uint8_t*>(std::aligned_alloc(8, buffer_bytes));
  *size = buffer_bytes;
  *max_records = 0;
}

std::string demangled(const char* name) {
  int status = 0;
  char* text = abi::__cxa_demangle(name, nullptr, nullptr, &status);
  std::string out = status == 0 && text ? text : name;
  std::free(text);
  return out;
}

void CUPTIAPI buffer_completed(CUcontext, std::uint32_t, std::uint8_t* buffer, std::size_t,
                               std::size_t valid) {
  CUpti_Activity* record = nullptr;
  std::lock_guard<std::mutex> lock(records_mutex);
  while (cuptiActivityGetNextRecord(buffer, valid, &record) == CUPTI_SUCCESS) {
    if (record->kind != CUPTI_ACTIVITY_KIND_CONCURRENT_KERNEL) continue;
    const auto* k = reinterpret_cast<const CUpti_ActivityKernel10*>(record);
    const std::uint64_t threads =
        std::uint64_t(k->gridX) * k->gridY * k->gridZ * k->blockX * k->blockY * k->blockZ;
    records.push_back({k->start, k->end, k->streamId, threads, demangled(k->name)});
  }
  std::free(buffer);
}

void write_trace() {
  cuptiActivityFlushAll(CUPTI_ACTIVITY_FLAG_FLUSH_FORCED);
  // "{pid}" in the path becomes the process id: two traced processes (the launcher's pair)
  // write two files.
  std::string path =
      std::getenv("COSIM_KERNEL_TRACE") ? std::getenv("COSIM_KERNEL_TRACE") : "kernel_trace.csv";
  if (const auto at = path.find("{pid}"); at != std::string::npos)
    path.replace(at, 5, std::to_string(::getpid()));
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (!out) {
    std::fprintf(stderr, "kernel_trace: cannot write %s\n", path.c_str());
    return;
  }
  std::fprintf(out, "start_ns,end_ns,stream,threads,name\n");
  std::lock_guard<std::mutex> lock(records_mutex);
  for (const KernelRecord& r : records) {
    std::string name = r.name;
    for (char& c : name)
      if (c == ',' || c == '\n') c = ' ';
    std::fprintf(out, "%llu,%llu,%u,%llu,%s\n", static_cast<unsigned long long>(r.start),
                 static_cast<unsigned long long>(r.end), r.stream,
                 static_cast<unsigned long long>(r.threads), name.c_str());
  }
  std::fclose(out);
  std::fprintf(stderr, "kernel_trace: %zu kernels\n", records.size());
}

}  // namespace

// Called by the CUDA driver at initialisation when CUDA_INJECTION64_PATH names this library.
extern "C" int InitializeInjection() {
  if (cuptiActivityRegisterCallbacks(buffer_requested, buffer_completed) != CUPTI_SUCCESS ||
      cuptiActivityEnable(CUPTI_ACTIVITY_KIND_CONCURRENT_KERNEL) != CUPTI_SUCCESS) {
    std::fprintf(stderr, "kernel_trace: CUPTI activity tracing could not be enabled\n");
    return 0;
  }
  std::atexit(write_trace);
  return 1;
}
