// fem_solver: the tool's transient heat conduction, standalone or as the coupling's tool partner.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/fem/fem_config.hpp"
#include "cosim/fem/runs.hpp"
#include "cosim/fem/tool_model.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("fem_solver", [&]() -> int {
    CLI::App app{"fem_solver: transient heat conduction in the cutting tool (P1 FEM)"};
    std::string scene_file, out_dir = "out/fem", backend_request, endpoint, log_level = "info";
    std::vector<std::string> overrides;
    app.add_option("--scene", scene_file, "scene file (TOML)")->required();
    app.add_option("--out", out_dir, "output folder (standalone runs)");
    app.add_option("--backend", backend_request, "cpu, cuda or auto (overrides fem.backend)")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
    app.add_option("--endpoint", endpoint,
                   "run as the tool partner of the coupling on this endpoint (ipc://... or tcp://...)");
    app.add_option("--set", overrides, "scene override dotted.key=value (repeatable)");
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      throw cosim::InputError(std::string("command line: ") + e.what() + " (see --help)");
    }
    cosim::setup_logging("fem_solver", log_level);
    cosim::Scene scene = cosim::Scene::from_file(scene_file);
    for (const auto& assignment : overrides) scene.apply_override(assignment);
    const cosim::fem::FemConfig config = cosim::fem::read_fem_config(scene);
    if (!endpoint.empty())
      throw cosim::InputError("--endpoint: the coupling partner mode is not built into this "
                              "fem_solver yet");
    scene.check_all_keys_known();
    const cosim::Backend backend =
        cosim::select_backend(backend_request.empty() ? config.backend : backend_request);
    const cosim::fem::ToolModel model = cosim::fem::build_tool_model(config);
    return cosim::fem::run_standalone(model, backend, out_dir, scene.canonical_hash());
  });
}
