// fem_solver: the tool's transient heat conduction, standalone or as the coupling's tool partner.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/channel.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/cutting_scene.hpp"
#include "cosim/coupling/print_keys_option.hpp"
#include "cosim/fem/explicit_bound.hpp"
#include "cosim/fem/fem_config.hpp"
#include "cosim/fem/runs.hpp"
#include "cosim/fem/tool_model.hpp"
#include "cosim/io/summary_json.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("fem_solver", [&]() -> int {
    CLI::App app{"fem_solver: transient heat conduction in the cutting tool (P1 FEM)"};
    std::string scene_file, out_dir = "out/fem", backend_request, endpoint, log_level = "info";
    std::vector<std::string> overrides;
    int device = 0;
    app.add_option("--scene", scene_file, "scene file (TOML)")->required();
    app.add_option("--out", out_dir,
                   "output folder (summary.json, probes.csv, energy.csv, tool.pvd)");
    app.add_option("--backend", backend_request, "cpu, cuda or auto (overrides fem.backend)")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
    cosim::add_device_options(app, device);
    cosim::keys::add_print_keys_option(app, "fem_solver");
    app.add_option("--endpoint", endpoint,
                   "run as the tool partner of the coupling on this endpoint (ipc://... or "
                   "tcp://...; overrides the scene's coupling.channel.endpoint)");
    bool partner = false, connect = false, check = false, reference = false,
         print_scene_hash = false;
    app.add_flag("--reference", reference,
                 "run as the reference solver: CPU, double, consistent capacity, direct sparse "
                 "Cholesky, the scheme of [fem.reference] (as fem.side = \"reference\" does)");
    app.add_flag("--print-scene-hash", print_scene_hash,
                 "print the scene's hash (docs/protocol.md, after --set overrides) and exit");
    app.add_flag("--check", check,
                 "validate the scene's FEM tables and exit (0: fine, 2: bad input)");
    app.add_flag("--partner", partner, "run as the tool partner on the scene's coupling.channel");
    app.add_flag("--connect", connect, "connect to the endpoint (the tool binds by default)");
    app.add_option("--set", overrides, "scene override dotted.key=value (repeatable)");
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
    if (const auto stop = cosim::parse_command_line(app, argc, argv)) return *stop;
    cosim::setup_logging("fem_solver", log_level);
    cosim::Scene scene = cosim::load_scene(scene_file, overrides);
    cosim::coupling::derive_cutting_scene(scene);  // a [cutting] scene's keys (docs/cutting.md)
    if (print_scene_hash) {
      std::printf("%016llx\n", static_cast<unsigned long long>(scene.canonical_hash()));
      return 0;
    }
    cosim::fem::FemConfig config = cosim::fem::read_fem_config(scene);
    if (reference) cosim::fem::apply_reference_settings(config);
    // The reference (by --reference or by fem.side) has set fem.backend to the CPU.
    if (config.reference && !backend_request.empty() && backend_request != "cpu")
      throw cosim::InputError(
          "the reference solver (--reference or fem.side = \"reference\") "
          "runs on the CPU: --backend " +
          backend_request + " cannot be combined with it");
    // The tables of the other programs (the launcher's [scene], the workpiece's [sph] and
    // [contact], the coupling's but its channel, which sph_solver checks) are theirs to check;
    // every key of fem_solver's own tables has been read by now, so a misspelt one is an error.
    // [coupling.channel] is fem_solver's too (read below): a misspelt key there is refused.
    {
      const cosim::SceneSection root = scene.root();
      for (const char* other : {"scene", "sph", "contact", "cutting"})
        if (root.has(other)) root.skip(other);
      if (const auto coupling = root.optional_section(cosim::keys::coupling::table))
        for (const std::string& key : coupling->keys())
          if (key != "channel") coupling->skip(key);
    }
    const auto role =
        connect ? cosim::coupling::ChannelRole::connect : cosim::coupling::ChannelRole::bind;
    cosim::coupling::ChannelOptions channel;
    channel.role = role;
    if (const auto coupling = scene.root().optional_section(cosim::keys::coupling::table))
      if (const auto section = coupling->optional_section(cosim::keys::coupling::channel_table))
        channel = cosim::coupling::channel_options_from_scene(*section, role);  // --check too
    if (!partner) channel.endpoint.clear();    // the scene's endpoint serves --partner only
    if (!channel.receive_deadline_from_scene)  // the workpiece's next window: its SPH steps
      channel.receive_deadline =
          cosim::coupling::window_receive_deadline(double(config.window_steps), 1.0);
    if (!endpoint.empty()) {
      channel.endpoint = endpoint;
      channel.address_named_by_scene = false;
      cosim::coupling::check_endpoint_security(channel);
    }
    if (partner && channel.endpoint.empty())
      throw cosim::InputError(
          "--partner: the scene has no coupling.channel.endpoint (or give --endpoint)");
    if (check) {
      scene.check_all_keys_known();
      if (!config.mesh_file.empty() && !std::filesystem::exists(config.mesh_file))
        throw cosim::InputError(scene_file + ": tool.mesh = \"" + config.mesh_file +
                                "\" does not exist");
      // The mesh as the run will read it (made by gmsh into the cache when it is not there yet):
      // its groups, the probes inside it, the interface.
      const cosim::fem::ToolModel model = cosim::fem::build_tool_model(config);
      const double bound = cosim::fem::check_explicit_time_step(model);
      if (std::isfinite(bound))
        spdlog::info(
            "forward Euler: fem.time_step = {} within the stability bound {} (full "
            "contact at the scene's conductance)",
            cosim::with_unit(config.time.time_step, "s"), cosim::with_unit(bound, "s"));
      spdlog::info(
          "{}: the scene is valid for fem_solver (tool mesh: {} nodes, {} triangles, {} "
          "boundary segments)",
          scene_file, model.mesh.node_count(), model.mesh.triangle_count(),
          model.interface.segment_count());
      return 0;
    }
    scene.check_all_keys_known();
    // From here on a stop signal ends the run by its failure path (stop_signals.hpp).
    cosim::install_stop_handlers();
    const std::uint64_t hash = scene.canonical_hash();
    nlohmann::json header = cosim::io::summary_header("fem_solver", config.scene_name, hash);
    header["mode"] = channel.endpoint.empty() ? "standalone" : "tool_partner";
    // A device that is not there is refused at the door, as the command line is: no summary.
    const cosim::Backend backend =
        cosim::select_backend(backend_request.empty() ? config.backend : backend_request, device);
    return cosim::io::run_with_summary(out_dir, header, [&] {
      const cosim::fem::ToolModel model = cosim::fem::build_tool_model(config);
      cosim::fem::check_explicit_time_step(model);
      if (!channel.endpoint.empty())
        return cosim::fem::run_tool_partner(model, backend, channel, out_dir, hash);
      return cosim::fem::run_standalone(model, backend, out_dir, hash);
    });
  });
}
