// The cutting scene's derivation (coupling/scene): the paper's particle counts from the rows,
// the tool's lowest point at the depth of cut and its edge `gap` before the workpiece, the SPH
// step from its stability rules, whole windows covering the cut, what both solvers read from the
// derived keys, and the refusals. Every expected value is computed here from the rules.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/coupling/cutting_scene.hpp"
#include "cosim/coupling/tool_shape.hpp"
#include "cosim/fem/fem_config.hpp"
#include "cosim/sph/config.hpp"
#include "cosim/sph/solver.hpp"
#include "input_error.hpp"
#include "test_paths.hpp"

namespace cosim {
namespace {

const char* cut_scene = R"(name = "cut"
[cutting]
cutting_speed = 241.0
uncut_chip_thickness = 0.1e-3
workpiece_length = 1.25e-3
workpiece_height = 0.3e-3
rows = 30
cut_length = 1.0e-3
[contact]
conductance = 1e8
[sph.material]
[sph.mechanics]
[sph.plasticity]
[sph.heat_conduction]
[tool]
rake_angle = 0.0
clearance_angle = 11.0
edge_radius = 5e-6
[tool.material]
[fem]
scheme = "backward_euler"
)";

coupling::CuttingPlan derived(Scene& scene) {
  const auto plan = coupling::derive_cutting_scene(scene);
  EXPECT_TRUE(plan.has_value());
  return *plan;
}

TEST(CuttingScene, RowsGiveThePapersSpacingsAndParticleCounts) {
  // PHYSICS.md section 1: dx = 0.3 mm / (ny - 1) and the authors' particle counts.
  const int rows[] = {30, 45, 60, 90, 120, 150, 210};
  const long counts[] = {3600, 8235, 14700, 33300, 59400, 93000, 182700};
  for (int k = 0; k < 7; ++k) {
    Scene scene = Scene::from_string(cut_scene, "cut.toml");
    scene.apply_override("cutting.rows=" + std::to_string(rows[k]));
    const coupling::CuttingPlan plan = derived(scene);
    EXPECT_NEAR(plan.spacing, 0.3e-3 / (rows[k] - 1), 1e-18) << rows[k];
    EXPECT_EQ(plan.particles(), counts[k]) << rows[k];
    // The SPH side makes exactly these particles from the derived keys.
    const sph::Config config = sph::read_config(scene.root());
    EXPECT_EQ(long(sph::initial_particles(config).size()), counts[k]) << rows[k];
  }
}

TEST(CuttingScene, TheToolsLowestPointIsAtTheDepthOfCutAndItsEdgeAGapBefore) {
  Scene scene = Scene::from_string(cut_scene, "cut.toml");
  const coupling::CuttingPlan plan = derived(scene);
  // Rake 0: the rake face is x = 0 and the edge arc's centre is at x = -r; tangent to the flank
  // line through the origin at 11 deg, its centre is at y = r (1 + sin a) / cos a.
  const double r = 5e-6, a = 11 * std::numbers::pi / 180;
  const double lowest = r * (1 + std::sin(a)) / std::cos(a) - r;
  EXPECT_NEAR(plan.tool_position[1] + lowest, plan.workpiece_height - 0.1e-3, 1e-12);
  EXPECT_NEAR(plan.tool_position[0], -plan.gap, 1e-15);  // the rake face is the foremost point
  EXPECT_NEAR(plan.gap, plan.spacing, 1e-18);            // the default gap
  // The FEM side reads the same placement and motion from the derived keys.
  const fem::FemConfig fem = fem::read_fem_config(scene);
  EXPECT_DOUBLE_EQ(fem.initial_position[0], plan.tool_position[0]);
  EXPECT_DOUBLE_EQ(fem.initial_position[1], plan.tool_position[1]);
  EXPECT_DOUBLE_EQ(fem.velocity[0], 241.0 / 60);
  EXPECT_DOUBLE_EQ(fem.time.time_step, plan.fem_time_step);
}

TEST(CuttingScene, ToolShapePointsAgreeWithTheGeometry) {
  // A rake angle leans the rake face back: its foremost point is then on the edge arc, r from
  // the centre; a negative rake leans it forward: the foremost point is on the face, at the top
  // of the band.
  coupling::ToolShape shape;
  shape.rake_angle = 10 * std::numbers::pi / 180;
  const coupling::ToolEdge edge = coupling::tool_edge(shape);
  const auto low = coupling::lowest_point(shape);
  EXPECT_NEAR(low[1], edge.centre[1] - shape.edge_radius, 1e-15);
  EXPECT_NEAR(coupling::foremost_x(shape, low[1], low[1] + 1e-4),
              edge.centre[0] + shape.edge_radius, 1e-15);
  shape.rake_angle = -10 * std::numbers::pi / 180;
  const coupling::ToolEdge negative = coupling::tool_edge(shape);
  const auto low2 = coupling::lowest_point(shape);
  const double top = low2[1] + 1e-4;
  const double along = (top - negative.rake_tangent[1]) / std::cos(shape.rake_angle);
  EXPECT_NEAR(coupling::foremost_x(shape, low2[1], top),
              negative.rake_tangent[0] - std::sin(shape.rake_angle) * along, 1e-15);
}

TEST(CuttingScene, TheFixedStepFollowsTheStabilityRulesAndWindowsCoverTheCut) {
  Scene scene = Scene::from_string(cut_scene, "cut.toml");
  const coupling::CuttingPlan plan = derived(scene);
  const double E = 110e9, nu = 0.35, rho = 4430;
  const double c0 = std::sqrt(E / (3 * (1 - 2 * nu)) / rho);
  const double vc = 241.0 / 60;
  const double cfl_step = 0.3 * 1.5 * plan.spacing / (c0 + 10 * vc);
  const double thermal_step = 0.25 * plan.spacing * plan.spacing * rho * 526 / 6.8;
  EXPECT_LT(cfl_step, thermal_step);
  EXPECT_NEAR(plan.time_step, cfl_step * (1 - 1e-3), 1e-24);
  EXPECT_EQ(plan.window_steps, 100);
  EXPECT_EQ(plan.steps, plan.windows * plan.window_steps);
  // Whole windows, the fewest that cover the gap and the cut.
  const double travel = plan.gap + 1.0e-3;
  EXPECT_GE(vc * plan.end_time, travel * (1 - 1e-12));
  EXPECT_LT(vc * (plan.end_time - 100 * plan.time_step), travel);
  EXPECT_NEAR(plan.fem_time_step, 100 * plan.time_step, 1e-22);
  const sph::Config config = sph::read_config(scene.root());
  EXPECT_DOUBLE_EQ(config.numerics.max_dt, plan.time_step);
  EXPECT_DOUBLE_EQ(config.end_time, plan.end_time);
  EXPECT_TRUE(config.domain.remove_leaving);
  // The solver's own stable step agrees with the fixed one (it starts at rest).
  sph::Solver<double> solver(config, Backend::cpu());
  EXPECT_DOUBLE_EQ(solver.dt(), plan.time_step);
}

TEST(CuttingScene, TheFixedRowsAreTheBottomTheLeftBelowMidHeightAndTheFarEnd) {
  Scene scene = Scene::from_string(cut_scene, "cut.toml");
  const coupling::CuttingPlan plan = derived(scene);
  const sph::HostParticles p = sph::initial_particles(sph::read_config(scene.root()));
  const double dx = plan.spacing, H = plan.workpiece_height, L = plan.workpiece_length;
  std::size_t fixed = 0, expected = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool bottom = p.y[i]<0.5 * dx, right = p.x[i]> L - 0.5 * dx;
    const bool left = p.x[i] < 0.5 * dx && p.y[i] <= 0.5 * H;
    expected += bottom || right || left;
    const bool held =
        (p.flags[i] & sph::prescribed_velocity_flag) && (p.flags[i] & sph::fixed_temperature_flag);
    fixed += held;
    EXPECT_EQ(held, bottom || right || left) << p.x[i] << ", " << p.y[i];
  }
  EXPECT_EQ(fixed, expected);
  EXPECT_EQ(expected, std::size_t(plan.columns + plan.rows - 1 + 14));  // 15 rows below mid
}

TEST(CuttingScene, RefusesImpossibleCutsAndConflictingKeys) {
  auto with = [](const std::string& setting) {
    Scene scene = Scene::from_string(cut_scene, "cut.toml");
    scene.apply_override(setting);
    return testing::input_error_of([&] { coupling::derive_cutting_scene(scene); });
  };
  EXPECT_NE(with("cutting.spacing=1e-5").find("exactly one of them"), std::string::npos);
  EXPECT_NE(with("cutting.uncut_chip_thickness=0.2e-3").find("below half the workpiece height"),
            std::string::npos);
  EXPECT_NE(with("cutting.cut_length=1.2e-3").find("fixed far end"), std::string::npos);
  EXPECT_NE(with("cutting.cutting_speed=-1").find("cutting.cutting_speed"), std::string::npos);
  // A low-level key the derivation sets, given otherwise in the scene: refused, naming both.
  const auto conflict = with("sph.dx=1e-6");
  EXPECT_NE(conflict.find("sph.dx = 1e-06 differs from"), std::string::npos) << conflict;
  EXPECT_NE(conflict.find("derived from [cutting] at cut.toml"), std::string::npos) << conflict;
  // The same value is accepted: a scene written out with its derived keys reads back.
  Scene scene = Scene::from_string(cut_scene, "cut.toml");
  const coupling::CuttingPlan plan = derived(scene);
  Scene back = Scene::from_string(scene.toml_text(), "back.toml");
  const auto again = coupling::derive_cutting_scene(back);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->steps, plan.steps);
  EXPECT_EQ(back.canonical_hash(), scene.canonical_hash());
}

TEST(CuttingScene, ASceneWithoutACuttingTableIsLeftAlone) {
  Scene scene = Scene::from_string("[sph]\ndx = 1e-5\n", "plain.toml");
  const std::string before = scene.canonical_text();
  EXPECT_FALSE(coupling::derive_cutting_scene(scene).has_value());
  EXPECT_EQ(scene.canonical_text(), before);
}

TEST(CuttingScene, TheShippedScenesDeriveAndValidate) {
  for (const char* name : {"cutting_ti6al4v.toml", "cutting_ti6al4v_adiabatic.toml"}) {
    Scene scene =
        Scene::from_file(testing::source_dir(COSIM_SOURCE_DIR) + "/launch/scenes/" + name);
    const coupling::CuttingPlan plan = derived(scene);
    EXPECT_EQ(plan.particles(), 3600) << name;
    EXPECT_NO_THROW(sph::read_config(scene.root())) << name;
  }
}

}  // namespace
}  // namespace cosim
