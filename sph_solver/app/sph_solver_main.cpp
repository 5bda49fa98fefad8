// sph_solver: the workpiece (thermo-mechanical SPH). Alone (sph_solver --scene S.toml), with a
// rigid tool when the scene has [tool] and [contact], or as the workpiece partner of the FEM
// tool (--endpoint E). A [cutting] scene's low-level keys are derived first (docs/cutting.md).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <sstream>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/progress_channel.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/core/stop_signals.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/cutting_scene.hpp"
#include "cosim/coupling/print_keys_option.hpp"
#include "cosim/io/atomic_file.hpp"
#include "cosim/io/summary_json.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/run.hpp"
#include "coupled_run.hpp"
#include "tool_partner.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("sph_solver", [&]() -> int {
    CLI::App app{"sph_solver: the workpiece, 2D plane-strain thermo-mechanical SPH"};
    std::string scene_file, out_dir = "out/sph", backend_request = "auto", endpoint,
                            log_level = "info", scene_record;
    std::vector<std::string> overrides;
    int device = 0, progress_fd = -1;
    app.add_option("--scene", scene_file, "scene file (TOML)")->required();
    app.add_option("--out", out_dir, "output folder");
    app.add_option("--backend", backend_request, "cpu, cuda or auto")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
    cosim::add_device_options(app, device);
    cosim::add_progress_option(app, progress_fd);
    cosim::keys::add_print_keys_option(app, "sph_solver");
    app.add_option("--endpoint", endpoint,
                   "run as the workpiece partner of the FEM tool on this endpoint (connects)");
    bool check = false, partner = false, rigid_tool = false;
    app.add_flag("--check", check,
                 "validate the scene for the run these arguments ask for, print what a cutting "
                 "scene derives, and exit (0: fine, 2: bad input)");
    app.add_flag("--partner", partner, "coupled mode on the scene's coupling.channel endpoint");
    app.add_flag("--rigid-tool", rigid_tool,
                 "cut with a rigid tool held at its initial temperature although the scene has the "
                 "FEM partner's tables ([fem], the tool's mesh and material), which it then does "
                 "not use (launch/cosim --fem none)");
    app.add_option("--set", overrides, "scene override dotted.key=value (repeatable)");
    app.add_option("--write-scene", scene_record,
                   "write the scene as run (overrides and derived keys in) to this TOML file");
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
    if (const auto stop = cosim::parse_command_line(app, argc, argv)) return *stop;
    cosim::setup_logging("sph_solver", log_level);
    cosim::Scene scene = cosim::load_scene(scene_file, overrides);
    const auto plan = cosim::coupling::derive_cutting_scene(scene);
    const cosim::SceneSection root = scene.root();
    const cosim::sph::Config config = cosim::sph::read_config(root);
    namespace coupled = cosim::sph::coupled;
    // The run: with the FEM partner (an endpoint), with a rigid tool (the scene has a tool and a
    // contact, no partner), or the workpiece alone.
    const bool with_partner = partner || !endpoint.empty();
    const bool with_tool = with_partner || root.has("tool") || root.has("contact");
    if (with_tool && !with_partner && (!root.has("tool") || !root.has("contact")))
      root.fail(root.has("tool") ? "contact" : "tool",
                "a run with a tool needs both [tool] (its shape and motion) and [contact] (the "
                "contact law)");
    std::optional<coupled::CoupledConfig> coupling;
    std::optional<coupled::RigidToolConfig> rigid;
    if (with_partner) {
      coupling = coupled::read_coupled_config(root, config, endpoint, coupled::ToolKind::partner);
      root.skip("tool");  // the FEM partner's (its shape, mesh, material, motion)
    } else if (with_tool) {
      coupling = coupled::read_coupled_config(root, config, "", coupled::ToolKind::rigid);
      rigid = coupled::read_rigid_tool(root, config.dx, rigid_tool);
    } else {
      cosim::sph::check_run_length(config, root);
      // Nothing here would use them: refused rather than ignored.
      for (const char* other : {"coupling", "fem"})
        if (root.has(other))
          root.fail(other, std::string("the scene has no tool ([tool] and [contact]), so the "
                                       "workpiece alone would not use [") +
                               other + "]");
    }
    if (root.has("scene")) root.skip("scene");
    scene.check_all_keys_known();
    if (plan) {
      std::istringstream lines(cosim::coupling::describe(*plan));
      for (std::string line; std::getline(lines, line);) spdlog::info("{}", line);
    }
    if (!scene_record.empty()) {
      cosim::io::AtomicFile file(scene_record);
      const std::string text = "# " + scene_file +
                               " as run: --set overrides and derived keys included\n" +
                               scene.toml_text() + "\n";
      std::fputs(text.c_str(), file.get());
      file.commit();
    }
    if (check) {
      spdlog::info("{}: the scene is valid for sph_solver ({})", scene_file,
                   with_partner ? "with the FEM partner"
                   : with_tool  ? "with a rigid tool, no FEM partner"
                                : "the workpiece alone");
      return 0;
    }
    // From here on a stop signal ends the run by its failure path (stop_signals.hpp).
    cosim::install_stop_handlers();
    cosim::open_progress_channel(progress_fd);
    nlohmann::json header =
        cosim::io::summary_header("sph_solver", config.name, scene.canonical_hash());
    header["mode"] = with_partner ? "workpiece_partner" : with_tool ? "rigid_tool" : "standalone";
    // A device that is not there is refused at the door, as the command line is: no summary.
    const cosim::Backend backend = cosim::select_backend(backend_request, device);
    return cosim::io::run_with_summary(out_dir, header, [&]() -> int {
      if (coupling) {
        std::unique_ptr<coupled::ToolPartner> tool;
        if (with_partner) {
          cosim::coupling::SolverIdentity self;
          self.solver_name = "sph_solver";
          self.solver_version = "0.1.0";
          self.role = cosim::coupling::SolverRole::workpiece;
          self.scene_hash = scene.canonical_hash();
          self.capabilities = {cosim::coupling::to_string(coupling->scheme),
                               backend.is_cuda() ? "cuda" : "cpu"};
          tool = coupled::remote_tool(coupling->channel, self, coupling->reply);
        } else {
          tool = coupled::rigid_tool(*rigid);
        }
        return coupled::run_coupled(config, *coupling, *tool, plan, backend, out_dir,
                                    scene.canonical_hash());
      }
      return cosim::sph::run_standalone(config, backend, out_dir, scene.canonical_hash());
    });
  });
}
