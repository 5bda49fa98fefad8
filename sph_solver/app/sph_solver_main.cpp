// sph_solver: the workpiece (thermo-mechanical SPH), standalone: sph_solver --scene S.toml.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/run.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("sph_solver", [&]() -> int {
    CLI::App app{"sph_solver: the workpiece, 2D plane-strain thermo-mechanical SPH"};
    std::string scene_file, out_dir = "out/sph", backend_request = "auto", endpoint,
                            log_level = "info";
    std::vector<std::string> overrides;
    app.add_option("--scene", scene_file, "scene file (TOML)")->required();
    app.add_option("--out", out_dir, "output folder");
    app.add_option("--backend", backend_request, "cpu, cuda or auto")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
    app.add_option("--endpoint", endpoint, "coupling endpoint (the coupled mode: a later issue)");
    app.add_option("--set", overrides, "scene override dotted.key=value (repeatable)");
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      throw cosim::InputError(std::string("command line: ") + e.what() + " (see --help)");
    }
    cosim::setup_logging("sph_solver", log_level);
    cosim::Scene scene = cosim::Scene::from_file(scene_file);
    for (const auto& assignment : overrides) scene.apply_override(assignment);
    const cosim::SceneSection root = scene.root();
    for (const char* partner : {"scene", "fem", "tool", "coupling"})
      if (root.has(partner)) root.skip(partner);
    const cosim::sph::Config config = cosim::sph::read_config(root);
    if (!endpoint.empty())
      throw cosim::InputError(
          "--endpoint: the coupled mode is not built into this sph_solver "
          "yet (the contact issue)");
    scene.check_all_keys_known();
    const cosim::Backend backend = cosim::select_backend(backend_request);
    return cosim::sph::run_standalone(config, backend, out_dir, scene.canonical_hash());
  });
}
