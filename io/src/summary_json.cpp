// summary.json: the common header fields, the placement record and an atomic write.
#include "cosim/io/summary_json.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"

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

void write_json_file(const std::string& path, const nlohmann::json& value) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream file(temporary);
    if (!file) throw InputError("cannot open " + temporary + " for writing");
    file << value.dump(2) << '\n';
    if (!file) throw InputError("cannot write " + temporary);
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error)
    throw InputError("cannot rename " + temporary + " to " + path + ": " + error.message());
}

}  // namespace cosim::io
