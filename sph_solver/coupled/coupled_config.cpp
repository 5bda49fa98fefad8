// Reading the workpiece side's coupling tables, every value with its unit and range.
#include "coupled_config.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <optional>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/coupling/sph_keys.hpp"

namespace cosim::sph::coupled {

CoupledConfig read_coupled_config(const SceneSection& root, const Config& sph,
                                  const std::string& endpoint_override, ToolKind tool) {
  CoupledConfig c;
  const bool partner = tool == ToolKind::partner;
  // A rigid tool needs no [coupling] table (windows of one step then); a partner does.
  namespace k = keys::coupling;
  const std::optional<SceneSection> table =
      partner ? std::optional<SceneSection>(root.section(k::table))
              : root.optional_section(k::table);
  // Without the table, every key's default.
  const std::string scheme = table ? table->choice(k::scheme) : std::string(*k::scheme.fallback);
  c.scheme = *coupling::scheme_from_string(scheme);  // choice() admits only the three
  c.window_steps = table ? table->integer(k::window_steps) : *k::window_steps.fallback;
  c.conservative = table ? table->boolean(k::conservative) : *k::conservative.fallback;
  const SceneSection& coupling = table ? *table : root;  // for messages
  if (!(sph.numerics.max_dt < 1e299))
    root.section(keys::sph::table)
        .section(keys::sph::time::table)
        .fail("max_dt",
              "a coupled run needs a fixed SPH step: set [sph.time] max_dt below the "
              "solver's stability bounds");
  c.window_length = double(c.window_steps) * sph.numerics.max_dt;
  c.windows = whole_count(sph.end_time / c.window_length);
  if (c.windows == 0)
    coupling.fail(table ? "window_steps" : "coupling",
                  "sph.time.end = " + with_unit(sph.end_time, "s") +
                      " must be a whole number (>= 1) of windows of " +
                      with_unit(c.window_length, "s") + " (window_steps x sph.time.max_dt)");
  if (partner) c.reply = read_reply_bounds(root, sph);
  // The contact law; heat crosses it with a partner always, with a rigid tool where the contact
  // has a conductance: the workpiece then needs a temperature.
  const SceneSection contact_table = root.section(keys::contact::table);
  if (!sph.modules.temperature() && (partner || contact_table.has(keys::contact::conductance)))
    root.section(keys::sph::table)
        .fail("heat_conduction",
              std::string(partner ? "a coupled run exchanges heat" : "the contact conducts heat") +
                  ": the workpiece needs a temperature ([sph.heat_conduction] "
                  "or plasticity)");
  c.contact = contact::read_contact_parameters(contact_table, sph.dx, sph.material.specific_heat);
  // The FEM's step must divide the window (sub-cycling: be the window).
  double fem_steps_per_window = 1;
  if (root.has(keys::fem::table) && partner) {
    const SceneSection fem = root.section(keys::fem::table);
    const double fem_dt = fem.number(keys::fem::time_step);
    const std::int64_t steps = whole_count(c.window_length / fem_dt);
    if (c.scheme == Scheme::subcycling && steps != 1)
      fem.fail("time_step",
               "coupling.scheme = \"subcycling\" takes one FEM step per window: "
               "fem.time_step must equal window_steps * sph.time.max_dt = " +
                   with_unit(c.window_length, "s"));
    if (steps == 0)
      fem.fail("time_step", "the coupling window (" + with_unit(c.window_length, "s") +
                                ") must be a whole number of FEM steps");
    fem_steps_per_window = double(steps);
    root.skip("fem");
  }
  if (!partner) {
    if (table && table->has(k::max_tool_temperature))
      table->skip("max_tool_temperature");  // a partner's bound: no partner here
    if (table && table->has(k::channel_table)) {
      // Derived for a partner (receive_deadline) or written by the scene: no channel here.
      table->skip("channel");
      spdlog::info("rigid tool: [coupling.channel] is not used without a FEM partner");
    }
    return c;
  }
  if (auto channel = coupling.optional_section(k::channel_table))
    c.channel = coupling::channel_options_from_scene(*channel, coupling::ChannelRole::connect);
  c.channel.role = coupling::ChannelRole::connect;
  if (!c.channel.receive_deadline_from_scene)  // the tool's answer takes its window's FEM steps
    c.channel.receive_deadline =
        coupling::window_receive_deadline(double(c.window_steps), fem_steps_per_window);
  if (!endpoint_override.empty()) {
    c.channel.endpoint = endpoint_override;
    c.channel.address_named_by_scene = false;
  }
  if (c.channel.endpoint.empty())
    coupling.fail("channel", "no endpoint: give --endpoint or [coupling.channel] endpoint");
  coupling::check_endpoint_security(c.channel);
  return c;
}

}  // namespace cosim::sph::coupled
