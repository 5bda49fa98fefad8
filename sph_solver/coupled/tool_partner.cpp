// The tool partners of the coupled run (tool_partner.hpp): the FEM over the channel, or rigid.
#include "tool_partner.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <utility>
#include <vector>

#include "cosim/contact/tool_outline.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/coupling_keys.hpp"

namespace cosim::sph::coupled {

namespace {

class RemoteTool final : public ToolPartner {
 public:
  RemoteTool(const coupling::ChannelOptions& channel, const coupling::SolverIdentity& self,
             const ReplyBounds& bounds)
      : endpoint_(channel.endpoint), session_(channel, self), check_(bounds) {}
  coupling::InterfaceDefinition start() override {
    const coupling::SolverIdentity partner = session_.handshake();
    name_ = partner.solver_name;
    description_ = partner.solver_name + " " + partner.solver_version + " (protocol " +
                   std::to_string(partner.major) + "." + std::to_string(partner.minor) + ") on " +
                   endpoint_;
    spdlog::info("partner {}", description_);
    coupling::InterfaceDefinition definition = session_.receive_interface();
    check_.interface(definition);
    return definition;
  }
  std::string description() const override { return description_; }
  std::string name() const override { return name_; }
  bool rigid() const override { return false; }
  void send_window(const coupling::WorkpieceToTool& loads) override {
    check_.window_sent(loads);
    session_.send_window(loads);
  }
  // Bounded by the scene before anything of it is used (the particles, the temperature range).
  coupling::ToolToWorkpiece receive_window_result() override {
    coupling::ToolToWorkpiece result = session_.receive_window_result();
    check_.check(result);
    return result;
  }
  void finish() override { session_.finish(); }
  void abort(const std::string& reason) noexcept override { session_.abort(reason); }

 private:
  std::string endpoint_, name_, description_;
  coupling::WorkpieceSession session_;
  ReplyCheck check_;
};

class RigidTool final : public ToolPartner {
 public:
  explicit RigidTool(const RigidToolConfig& c) : config_(c) {}
  coupling::InterfaceDefinition start() override {
    contact::ToolOutlineSpec spec;
    spec.rake_angle = config_.shape.rake_angle;
    spec.clearance_angle = config_.shape.clearance_angle;
    spec.edge_radius = config_.shape.edge_radius;
    spec.rake_length = config_.shape.height;
    spec.clearance_length = config_.shape.width;
    spec.body_length = 0;  // the flank face meets the back face, as the FEM tool's does
    spec.segment_length = config_.segment_length;
    const double sweep = coupling::tool_edge(config_.shape).arc_sweep;
    spec.edge_segments = std::max(
        12, int(std::ceil(config_.shape.edge_radius * sweep / (0.5 * spec.segment_length))));
    coupling::InterfaceDefinition d = contact::make_tool_outline(spec);
    for (int k = 0; k < 2; ++k) {
      d.initial_position[k] = config_.initial_position[k];
      d.velocity[k] = config_.velocity[k];
    }
    d.initial_temperature = config_.temperature;
    nodes_ = d.node_count();
    spdlog::info(
        "no FEM partner: a rigid tool of {} segments held at {} (the heat it takes "
        "leaves the model, booked as the tool's)",
        d.segment_count(), with_unit(config_.temperature, "K"));
    return d;
  }
  std::string description() const override {
    return "rigid tool held at " + with_unit(config_.temperature, "K");
  }
  std::string name() const override { return "rigid_tool"; }
  bool rigid() const override { return true; }
  void send_window(const coupling::WorkpieceToTool& loads) override {
    pending_index_ = loads.window_index;
    pending_heat_ = loads.heat_out_of_workpiece + loads.friction_heat_to_tool;
  }
  coupling::ToolToWorkpiece receive_window_result() override {
    coupling::ToolToWorkpiece result;
    result.window_index = pending_index_;
    result.boundary_temperature.assign(nodes_, config_.temperature);
    result.heat_into_tool = pending_heat_;
    heat_taken_ += pending_heat_;
    result.tool_internal_energy = heat_taken_;
    return result;
  }
  void finish() override {}
  void abort(const std::string&) noexcept override {}

 private:
  RigidToolConfig config_;
  std::size_t nodes_ = 0;
  std::uint64_t pending_index_ = 0;
  double pending_heat_ = 0, heat_taken_ = 0;
};

}  // namespace

std::unique_ptr<ToolPartner> remote_tool(const coupling::ChannelOptions& channel,
                                         const coupling::SolverIdentity& self,
                                         const ReplyBounds& bounds) {
  return std::make_unique<RemoteTool>(channel, self, bounds);
}

std::unique_ptr<ToolPartner> rigid_tool(const RigidToolConfig& config) {
  return std::make_unique<RigidTool>(config);
}

RigidToolConfig read_rigid_tool(const SceneSection& root, double particle_spacing,
                                bool partner_tables_unused) {
  RigidToolConfig c;
  namespace k = keys::tool;
  const SceneSection tool = root.section(k::table);
  c.shape = coupling::read_tool_shape(tool);
  if (tool.has(k::initial_position)) {
    const auto p = tool.numbers(k::initial_position);
    c.initial_position = {p[0], p[1]};
  }
  if (tool.has(k::velocity)) {
    const auto v = tool.numbers(k::velocity);
    c.velocity = {v[0], v[1]};
  }
  c.temperature = tool.number(k::initial_temperature);
  c.segment_length = particle_spacing;
  // What a FEM partner would have used.
  std::vector<std::pair<SceneSection, std::string>> unused;
  for (const char* key :
       {"mesh", "mesh_cache", "mesh_size_edge", "mesh_size_far", "mesh_grading", "material"})
    if (tool.has(key)) unused.emplace_back(tool, key);
  if (root.has("fem")) unused.emplace_back(root, "fem");
  if (const auto coupling = root.optional_section(keys::coupling::table);
      coupling && coupling->has(keys::coupling::channel_table))
    unused.emplace_back(*coupling, "channel");
  std::string names;
  for (const auto& [section, key] : unused) {
    if (!partner_tables_unused)
      section.fail(key,
                   "a run with a rigid tool (no FEM partner) would not use it: give the FEM "
                   "partner's endpoint (--endpoint, or launch/cosim SCENE), or --rigid-tool "
                   "(launch/cosim SCENE --fem none) to run without it knowingly");
    section.skip(key);
    names +=
        (names.empty() ? "" : ", ") + (section.path().empty() ? key : section.path() + "." + key);
  }
  if (!names.empty())
    spdlog::info("rigid tool (--rigid-tool): {} belong to the FEM partner and are not used", names);
  return c;
}

}  // namespace cosim::sph::coupled
