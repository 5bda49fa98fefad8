// summary.json: the common header fields, the placement record and an atomic write.
#include "cosim/io/summary_json.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/io/atomic_file.hpp"

namespace cosim::io {

std::string hash_hex(std::uint64_t hash) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

nlohmann::json summary_header(const std::string& program, const std::string& scene_name,
                              std::uint64_t scene_hash) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &utc);
  nlohmann::json summary;
  summary["program"] = program;
  summary["scene"] = scene_name;
  summary["scene_hash"] = hash_hex(scene_hash);
  summary["written_utc"] = when;
  return summary;
}

nlohmann::json placement_record(const Backend& backend) {
  auto environment = [](const char* name) -> nlohmann::json {
    const auto value = environment_value(name);
    return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
  };
  nlohmann::json record;
  record["backend"] = to_string(backend.kind());
  record["device_index"] =
      backend.is_cuda() ? nlohmann::json(backend.device()) : nlohmann::json(nullptr);
  record["device_requested"] = backend.requested_device() >= 0
                                   ? nlohmann::json(backend.requested_device())
                                   : nlohmann::json(nullptr);
  record["device_name"] = backend.device_name();
  record["pci_bus_id"] =
      backend.is_cuda() ? nlohmann::json(backend.pci_bus_id()) : nlohmann::json(nullptr);
  record["cuda_visible_devices"] = environment("CUDA_VISIBLE_DEVICES");
  record["cuda_device_order"] = environment("CUDA_DEVICE_ORDER");
  return record;
}

void record_failure(nlohmann::json& summary, const std::exception& error) {
  const auto* known = dynamic_cast<const Error*>(&error);
  const auto* stop = dynamic_cast<const StopRequested*>(&error);
  summary["status"] = stop                                          ? "stopped"
                      : dynamic_cast<const NumericalError*>(&error) ? "numerical_failure"
                                                                    : "failed";
  summary["exit_code"] = known ? known->exit_code() : int(ExitCode::internal_error);
  summary["reason"] = error.what();
  if (stop) summary["signal"] = signal_name(stop->signal());
}

int run_with_summary(const std::string& out_dir, nlohmann::json header,
                     const std::function<int()>& run) {
  namespace fs = std::filesystem;
  const fs::path path = fs::path(out_dir) / "summary.json";
  auto written = [&path] {
    std::error_code error;
    const auto time = fs::last_write_time(path, error);
    return error ? fs::file_time_type::min() : time;
  };
  const fs::file_time_type before = written();
  try {
    return run();
  } catch (const std::exception& error) {
    if (written() == before) {  // the run wrote none: its set-up failed
      record_failure(header, error);
      header["stage"] = "setup";
      try {
        std::error_code ignored;
        fs::create_directories(out_dir, ignored);
        write_json_file(path.string(), header);
      } catch (...) {  // no folder to write into (a bad --out): the error message says why
      }
    }
    throw;
  }
}

void write_json_file(const std::string& path, const nlohmann::json& value) {
  AtomicFile file(path);
  const std::string text = value.dump(2) + "\n";
  std::fwrite(text.data(), 1, text.size(), file.get());
  file.commit();
}

}  // namespace cosim::io
