// summary.json: the common header fields and an atomic write.
#include "cosim/io/summary_json.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>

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
