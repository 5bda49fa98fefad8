// fem_solver: the tool's transient heat conduction, standalone or as the coupling's tool partner.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/coupling/channel.hpp"
#include "cosim/fem/fem_config.hpp"
#include "cosim/fem/runs.hpp"
#include "cosim/fem/tool_model.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("fem_solver", [&]() -> int {
    CLI::App app{"fem_solver: transient heat conduction in the cutting tool (P1 FEM)"};
    std::string scene_file, out_dir = "out/fem", backend_request, endpoint, log_level = "info";
    std::vector<std::string> overrides;
    app.add_option("--scene", scene_file, "scene file (TOML)")->required();
    app.add_option("--out", out_dir, "output folder (summary.json, probes.csv, energy.csv, tool.pvd)");
    app.add_option("--backend", backend_request, "cpu, cuda or auto (overrides fem.backend)")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
    app.add_option("--endpoint", endpoint,
                   "run as the tool partner of the coupling on this endpoint (ipc://... or "
                   "tcp://...; overrides the scene's coupling.channel.endpoint)");
    bool partner = false, connect = false;
    app.add_flag("--partner", partner, "run as the tool partner on the scene's coupling.channel");
    app.add_flag("--connect", connect, "connect to the endpoint (the tool binds by default)");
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
    const auto role =
        connect ? cosim::coupling::ChannelRole::connect : cosim::coupling::ChannelRole::bind;
    cosim::coupling::ChannelOptions channel;
    channel.role = role;
    if (const auto coupling = scene.root().optional_section("coupling"))
      if (const auto section = coupling->optional_section("channel"))
        if (partner || !endpoint.empty())
          channel = cosim::coupling::channel_options_from_scene(*section, role);
    if (!endpoint.empty()) {
      channel.endpoint = endpoint;
      channel.address_named_by_scene = false;
      cosim::coupling::check_endpoint_security(channel);
    }
    if (partner && channel.endpoint.empty())
      throw cosim::InputError(
          "--partner: the scene has no coupling.channel.endpoint (or give --endpoint)");
    // Keys of tables other parts of the program read (the workpiece's, the launcher's) are the
    // scene's business, not ours, in partner mode: the check covers what fem_solver reads.
    if (channel.endpoint.empty())
      scene.check_all_keys_known();
    else
      spdlog::warn(
          "partner mode: keys of the scene outside what fem_solver reads are not checked "
          "here (the workpiece partner reads them)");
    const cosim::Backend backend =
        cosim::select_backend(backend_request.empty() ? config.backend : backend_request);
    const cosim::fem::ToolModel model = cosim::fem::build_tool_model(config);
    if (!channel.endpoint.empty())
      return cosim::fem::run_tool_partner(model, backend, channel, out_dir, scene.canonical_hash());
    return cosim::fem::run_standalone(model, backend, out_dir, scene.canonical_hash());
  });
}
