// summary.json: a run's one-file record (scene, backends, steps, timings, energy, headline
// results).
//
//   nlohmann::json summary = cosim::io::summary_header("fem_solver", scene_name, scene_hash);
//   summary["steps"] = 1000;  summary["time_per_step_s"] = 2.1e-6;
//   cosim::io::write_json_file(out / "summary.json", summary);
//
// Convention: every number's key ends with its unit ("wall_time_s", "peak_temperature_K",
// "heat_into_tool_J_per_m"), since JSON has no place for one.
#pragma once

#include <cstdint>
#include <exception>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace cosim {
class Backend;
}

namespace cosim::io {

// The fields every summary starts with: program, scene name, scene hash (16 hex digits),
// and the UTC time of writing (ISO 8601).
nlohmann::json summary_header(const std::string& program, const std::string& scene_name,
                              std::uint64_t scene_hash);

// Where the run ran, for summary["placement"]: backend ("cpu"/"cuda"), device_index (null on the
// CPU), device_requested (the --device given, kept when the CPU ignored it), device_name,
// pci_bus_id (null on the CPU), cuda_visible_devices and cuda_device_order as this process saw
// them (null when unset).
nlohmann::json placement_record(const Backend& backend);

// The scene hash as the summary and the logs write it: 16 lower-case hex digits.
std::string hash_hex(std::uint64_t hash);

// A failed run's fields: status ("stopped" for a stop signal, "numerical_failure" for a
// NumericalError, else "failed"), exit_code (the one the process ends with), reason (the error's
// message) and, when stopped, signal ("SIGTERM"). The run adds its last complete window.
void record_failure(nlohmann::json& summary, const std::exception& error);

// Runs a solver's run, which writes OUT/summary.json on its own ways out; when it throws without
// having written one (a failure in its set-up: the channel, the model, the output folder), writes
// `header` with the failure's fields and "stage": "setup" there (when the folder can be made),
// then rethrows. So every run that got this far leaves a summary.json.
int run_with_summary(const std::string& out_dir, nlohmann::json header,
                     const std::function<int()>& run);

// Writes `value` pretty-printed to `path`, atomically (a temporary file renamed into place),
// so a reader never sees half a file. Throws cosim::InputError naming the file on failure.
void write_json_file(const std::string& path, const nlohmann::json& value);

}  // namespace cosim::io
