// The registry of scene keys against the solvers: every shipped scene (launch/scenes) read as
// sph_solver and fem_solver read it has every key known and every key read through a declaration
// that the registry lists; the structs' own defaults are the declared ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>

#include "cosim/contact/contact_parameters.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/coupling/channel.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/cutting_scene.hpp"
#include "cosim/coupling/fem_keys.hpp"
#include "cosim/coupling/scene_registry.hpp"
#include "cosim/coupling/sph_keys.hpp"
#include "cosim/coupling/tool_shape.hpp"
#include "cosim/fem/fem_config.hpp"
#include "cosim/sph/config.hpp"
#include "coupled_config.hpp"
#include "test_paths.hpp"
#include "tool_partner.hpp"

namespace cosim {
namespace {

std::vector<std::string> shipped_scenes() {
  std::vector<std::string> files;
  const auto folder =
      std::filesystem::path(testing::source_dir(COSIM_SOURCE_DIR)) / "launch/scenes";
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    if (entry.path().extension() == ".toml") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

std::set<std::string> registered_paths() {
  std::set<std::string> paths;
  for (const auto& table : keys::registry())
    for (const auto& key : table.keys) paths.insert(key.path);
  return paths;
}

// Every key read by declaration, none by name, every declaration in the registry.
void expect_declared_reads(const Scene& scene, const std::string& side) {
  EXPECT_EQ(scene.keys_read_without_declaration(), std::vector<std::string>{})
      << scene.source_name() << " (" << side << "): keys read without a declaration";
  const auto registered = registered_paths();
  for (const auto& path : scene.declarations_read())
    EXPECT_TRUE(registered.count(path))
        << path << " is declared but missing from the registry (coupling/scene/scene_registry.cpp)";
}

// As sph_solver reads the scene: with the FEM partner where it has [fem], else with a rigid tool
// where it has a tool, else the workpiece alone.
void read_as_sph_solver(Scene& scene) {
  coupling::derive_cutting_scene(scene);
  const SceneSection root = scene.root();
  const sph::Config config = sph::read_config(root);
  namespace coupled = sph::coupled;
  if (root.has("fem")) {
    coupled::read_coupled_config(root, config, "ipc:///tmp/cosim-registry-test",
                                 coupled::ToolKind::partner);
    root.skip("tool");
  } else if (root.has("tool") || root.has("contact")) {
    coupled::read_coupled_config(root, config, "", coupled::ToolKind::rigid);
    coupled::read_rigid_tool(root, config.dx, false);
  } else {
    sph::check_run_length(config, root);
  }
  if (root.has("scene")) root.skip("scene");
  scene.check_all_keys_known();
}

void read_as_fem_solver(Scene& scene) {
  coupling::derive_cutting_scene(scene);
  fem::read_fem_config(scene);
  const SceneSection root = scene.root();
  for (const char* other : {"scene", "sph", "contact", "coupling", "cutting"})
    if (root.has(other)) root.skip(other);
  if (const auto coupling = root.optional_section(keys::coupling::table))
    if (const auto channel = coupling->optional_section(keys::coupling::channel_table))
      coupling::channel_options_from_scene(*channel, coupling::ChannelRole::bind);
  scene.check_all_keys_known();
}

TEST(SceneRegistry, ShippedScenesAreReadThroughDeclarationsOnly) {
  const auto files = shipped_scenes();
  ASSERT_GE(files.size(), 5u);
  for (const auto& file : files) {
    SCOPED_TRACE(file);
    Scene probe = Scene::from_file(file);
    if (probe.root().has("sph")) {
      Scene scene = Scene::from_file(file);
      EXPECT_NO_THROW(read_as_sph_solver(scene));
      expect_declared_reads(scene, "sph_solver");
    }
    if (probe.root().has("fem")) {
      Scene scene = Scene::from_file(file);
      EXPECT_NO_THROW(read_as_fem_solver(scene));
      expect_declared_reads(scene, "fem_solver");
    }
  }
}

// A declared table has its keys listed: under its own registry table, or (a sub-table such as
// sph.boundary[].region) in the table above it.
TEST(SceneRegistry, EveryDeclaredTableHasItsKeysListed) {
  const auto paths = registered_paths();
  for (const auto& table : keys::registry())
    for (const auto& key : table.keys) {
      if ((key.kind != "table" && key.kind != "tables") || key.path == "scene") continue;
      const auto below = paths.lower_bound(key.path + ".");
      const bool listed = below != paths.end() && below->rfind(key.path + ".", 0) == 0;
      EXPECT_TRUE(listed) << "[" << key.path
                          << "] is declared, but none of its keys is in the registry";
    }
}

TEST(SceneRegistry, TheStructsDefaultsAreTheDeclaredOnes) {
  const sph::JohnsonCook jc;
  namespace p = keys::sph::plasticity;
  EXPECT_EQ(jc.A, *p::A.fallback);
  EXPECT_EQ(jc.B, *p::B.fallback);
  EXPECT_EQ(jc.C, *p::C.fallback);
  EXPECT_EQ(jc.m, *p::m.fallback);
  EXPECT_EQ(jc.n, *p::n.fallback);
  EXPECT_EQ(jc.reference_temperature, *p::reference_temperature.fallback);
  EXPECT_EQ(jc.melting_temperature, *p::melting_temperature.fallback);
  EXPECT_EQ(jc.reference_strain_rate, *p::reference_strain_rate.fallback);

  const contact::ContactParameters contact;
  namespace c = keys::contact;
  EXPECT_EQ(contact.penalty_stiffness, *c::penalty_stiffness.fallback);
  EXPECT_EQ(contact.friction_coefficient, *c::friction_coefficient.fallback);
  EXPECT_EQ(contact.friction_heat_fraction, *c::friction_heat_fraction.fallback);
  EXPECT_EQ(contact.friction_heat_to_tool, *c::friction_heat_to_tool.fallback);
  EXPECT_EQ(contact.contact_conductance, *c::conductance.fallback);
  EXPECT_EQ(contact.specific_heat, *keys::sph::material::specific_heat.fallback);

  const double degree = std::numbers::pi / 180;
  namespace t = keys::tool;
  const coupling::ToolShape shape;
  EXPECT_NEAR(shape.rake_angle, *t::rake_angle.fallback * degree, 1e-10);
  EXPECT_NEAR(shape.clearance_angle, *t::clearance_angle.fallback * degree, 1e-10);
  EXPECT_EQ(shape.edge_radius, *t::edge_radius.fallback);
  EXPECT_EQ(shape.height, *t::height.fallback);
  EXPECT_EQ(shape.width, *t::width.fallback);
  const fem::ToolGeometry geometry;
  EXPECT_NEAR(geometry.clearance_angle, *t::clearance_angle.fallback * degree, 1e-5);
  EXPECT_EQ(geometry.edge_radius, *t::edge_radius.fallback);
  EXPECT_EQ(geometry.mesh_size_edge, *t::mesh_size_edge.fallback);
  EXPECT_EQ(geometry.mesh_size_far, *t::mesh_size_far.fallback);
  EXPECT_EQ(geometry.mesh_grading, *t::mesh_grading.fallback);

  const coupling::ChannelOptions channel;
  namespace ch = keys::channel;
  EXPECT_EQ(channel.connect_deadline.count(), std::lround(*ch::connect_deadline.fallback * 1000));
  EXPECT_EQ(channel.receive_deadline.count(), std::lround(*ch::receive_deadline.fallback * 1000));
  EXPECT_EQ(channel.heartbeat_interval.count(),
            std::lround(*ch::heartbeat_interval.fallback * 1000));
  EXPECT_EQ(channel.heartbeat_timeout.count(), std::lround(*ch::heartbeat_timeout.fallback * 1000));
  EXPECT_EQ(channel.max_message_bytes, *ch::max_message_bytes.fallback);

  // The FEM's time options: one CG iteration limit (the reader's, 5000).
  const fem::TimeOptions time;
  EXPECT_EQ(time.cg_max_iterations, *keys::fem::cg_max_iterations.fallback);
  EXPECT_EQ(time.cg_tolerance, *keys::fem::cg_tolerance.fallback);
  EXPECT_EQ(time.scheme, fem::TimeScheme::forward_euler);
  EXPECT_EQ(std::string(*keys::fem::scheme.fallback), "forward_euler");
}

}  // namespace
}  // namespace cosim
