// sph_solver: the workpiece (thermo-mechanical SPH), standalone: sph_solver --scene S.toml.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <optional>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/run.hpp"
#include "coupled_run.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("sph_solver", [&]() -> int {
    CLI::App app{"sph_solver: the workpiece, 2D plane-strain thermo-mechanical SPH"};
    std::string scene_file, out_dir = "out/sph", backend_request = "auto", endpoint,
                            log_level = "info";
    std::vector<std::string> overrides;
    int device = 0;
    app.add_option("--scene", scene_file, "scene file (TOML)")->required();
    app.add_option("--out", out_dir, "output folder");
    app.add_option("--backend", backend_request, "cpu, cuda or auto")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
    cosim::add_device_options(app, device);
    app.add_option("--endpoint", endpoint,
                   "run as the workpiece partner of the coupling on this endpoint (connects)");
    bool check = false, partner = false;
    app.add_flag("--check", check, "validate the scene and exit (0: fine, 2: bad input)");
    app.add_flag("--partner", partner, "coupled mode on the scene's coupling.channel endpoint");
    app.add_option("--set", overrides, "scene override dotted.key=value (repeatable)");
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
    if (const auto stop = cosim::parse_command_line(app, argc, argv)) return *stop;
    cosim::setup_logging("sph_solver", log_level);
    cosim::Scene scene = cosim::load_scene(scene_file, overrides);
    const cosim::SceneSection root = scene.root();
    const cosim::sph::Config config = cosim::sph::read_config(root);
    // A scene with a [coupling] table is a coupled scene: its [coupling] and [contact] tables are
    // ours (read and checked); the tool's tables are the FEM partner's (skipped, so that an
    // unknown key anywhere else is still caught).
    const bool coupled = partner || !endpoint.empty() || (check && root.has("coupling"));
    std::optional<cosim::sph::coupled::CoupledConfig> coupling;
    if (coupled)
      coupling = cosim::sph::coupled::read_coupled_config(
          root, config, endpoint.empty() && check ? "ipc:///tmp/cosim-check" : endpoint);
    for (const char* other : {"scene", "fem", "tool", "coupling", "contact"}) {
      const bool ours =
          coupled && (std::string(other) == "coupling" || std::string(other) == "contact");
      if (root.has(other) && !ours) root.skip(other);
    }
    scene.check_all_keys_known();
    if (check) {
      spdlog::info("{}: the scene is valid for sph_solver{}", scene_file,
                   coupled ? " (coupled)" : "");
      return 0;
    }
    const cosim::Backend backend = cosim::select_backend(backend_request, device);
    if (coupling)
      return cosim::sph::coupled::run_workpiece_partner(config, *coupling, backend, out_dir,
                                                        scene.canonical_hash());
    return cosim::sph::run_standalone(config, backend, out_dir, scene.canonical_hash());
  });
}
