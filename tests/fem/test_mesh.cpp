// Meshes: the generated tool mesh (gmsh) has its groups and a counter-clockwise boundary whose
// enclosed area is the mesh's; cached meshes are reused; bad MSH files are refused naming the
// entity (missing group, inverted or degenerate triangle, unused node, a group line off the
// boundary, wrong version, garbage).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/fem/mesh.hpp"
#include "cosim/fem/tool_mesh.hpp"

using namespace cosim::fem;
#include "scratch_dir.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scratch() { return cosim::fem::testing::scratch_dir("cosim_fem_mesh_test"); }

bool have_gmsh() { return std::system("gmsh --version > /dev/null 2>&1") == 0; }

// A unit square of two triangles (nodes 1..4 counter-clockwise), groups "bottom" and "top".
// The pieces can be replaced to make a bad mesh.
struct SquareMsh {
  std::string nodes = "1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n";
  int node_count = 4;
  std::string triangles = "10 1 2 3\n11 1 3 4\n";
  std::string bottom_line = "20 1 2\n";
  std::string version = "4.1";
  std::string text() const {
    std::string node_tags, node_coords;
    std::istringstream in(nodes);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string tag, x, y, z;
      fields >> tag >> x >> y >> z;
      node_tags += tag + "\n";
      node_coords += x + " " + y + " " + z + "\n";
    }
    const int triangle_count = int(std::count(triangles.begin(), triangles.end(), '\n'));
    return "$MeshFormat\n" + version +
           " 0 8\n$EndMeshFormat\n"
           "$PhysicalNames\n2\n1 1 \"bottom\"\n1 2 \"top\"\n$EndPhysicalNames\n"
           "$Entities\n0 2 1 0\n"
           "1 0 0 0 1 0 0 1 1 0\n"
           "2 0 1 0 1 1 0 1 2 0\n"
           "1 0 0 0 1 1 0 0 0\n$EndEntities\n"
           "$Nodes\n1 " +
           std::to_string(node_count) + " 1 " + std::to_string(node_count) + "\n2 1 0 " +
           std::to_string(node_count) + "\n" + node_tags + node_coords +
           "$EndNodes\n"
           "$Elements\n3 " +
           std::to_string(triangle_count + 2) +
           " 10 30\n"
           "1 1 1 1\n" +
           bottom_line +
           "1 2 1 1\n21 3 4\n"
           "2 1 2 " +
           std::to_string(triangle_count) + "\n" + triangles + "$EndElements\n";
  }
};

std::string error_reading(const std::string& text) {
  const fs::path file = scratch() / "mesh.msh";
  std::ofstream(file) << text;
  try {
    read_msh41(file.string());
  } catch (const cosim::InputError& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST(MshReader, ReadsAGoodSquare) {
  const fs::path file = scratch() / "square.msh";
  std::ofstream(file) << SquareMsh{}.text();
  const TriangleMesh mesh = read_msh41(file.string());
  EXPECT_EQ(mesh.node_count(), 4u);
  EXPECT_EQ(mesh.triangle_count(), 2u);
  EXPECT_EQ(mesh.boundary.size(), 4u);
  EXPECT_GE(mesh.find_group("bottom"), 0);
  EXPECT_GE(mesh.find_group("top"), 0);
  // The bottom edge runs 1 -> 2 (interior on its left).
  const int bottom = mesh.find_group("bottom");
  int found = 0;
  for (const auto& e : mesh.boundary)
    if (e.group == bottom) {
      EXPECT_EQ(mesh.x[e.a], 0.0);
      EXPECT_EQ(mesh.x[e.b], 1.0);
      ++found;
    }
  EXPECT_EQ(found, 1);
}

TEST(MshReader, MissingGroupIsNamed) {
  const fs::path file = scratch() / "square.msh";
  std::ofstream(file) << SquareMsh{}.text();
  const TriangleMesh mesh = read_msh41(file.string());
  try {
    mesh.require_group("rake");
    FAIL();
  } catch (const cosim::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("'rake'"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("'bottom'"), std::string::npos) << error.what();
  }
}

TEST(MshReader, BadMeshesAreRefusedNamingTheEntity) {
  SquareMsh inverted;
  inverted.triangles = "10 1 2 3\n11 1 4 3\n";
  EXPECT_NE(error_reading(inverted.text()).find("triangle element 11 is inverted"),
            std::string::npos)
      << error_reading(inverted.text());

  SquareMsh degenerate;
  degenerate.nodes = "1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0.5 0.5 0\n";
  EXPECT_NE(error_reading(degenerate.text())
                .find("triangle element 11 is degenerate (area 0.000 m2 for a longest edge of "
                      "1.414 m)"),
            std::string::npos)
      << error_reading(degenerate.text());

  SquareMsh unused;
  unused.nodes += "5 2 2 0\n";
  unused.node_count = 5;
  EXPECT_NE(error_reading(unused.text()).find("node 5 is used by no triangle"), std::string::npos)
      << error_reading(unused.text());

  SquareMsh off_boundary;
  off_boundary.bottom_line = "20 1 3\n";  // the diagonal, inside the mesh
  EXPECT_NE(
      error_reading(off_boundary.text()).find("group 'bottom' is not an edge of the mesh boundary"),
      std::string::npos)
      << error_reading(off_boundary.text());

  SquareMsh missing_node;
  missing_node.triangles = "10 1 2 3\n11 1 3 9\n";
  EXPECT_NE(error_reading(missing_node.text()).find("triangle element 11 refers to node 9"),
            std::string::npos)
      << error_reading(missing_node.text());

  SquareMsh old_version;
  old_version.version = "2.2";
  EXPECT_NE(error_reading(old_version.text()).find("version 2.2 is not supported"),
            std::string::npos);

  EXPECT_NE(error_reading("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 x\n")
                .find(":5: expected an integer"),
            std::string::npos)
      << error_reading("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 x\n");
  EXPECT_NE(error_reading("hello\n").find("expected a section"), std::string::npos);

  // A count no file of this size can hold fails at the count, before any allocation.
  std::string huge = SquareMsh{}.text();
  const std::string block = "\n2 1 0 4\n";
  ASSERT_NE(huge.find(block), std::string::npos);
  huge.replace(huge.find(block), block.size(), "\n2 1 0 999999999999\n");
  EXPECT_NE(error_reading(huge).find("the number of nodes in a block is 999999999999: not a count"),
            std::string::npos)
      << error_reading(huge);
  EXPECT_NE(error_reading("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n-3 1 1 1\n")
                .find("the number of node blocks is -3"),
            std::string::npos);
  EXPECT_THROW(read_msh41("/nonexistent/tool.msh"), cosim::InputError);
}

TEST(ToolMesh, GeneratedMeshHasGroupsAndACounterClockwiseBoundary) {
  if (!have_gmsh()) GTEST_SKIP() << "gmsh not installed";
  ToolGeometry g;
  g.clearance_angle = 11 * std::numbers::pi / 180;
  g.rake_angle = 5 * std::numbers::pi / 180;
  g.mesh_size_far = 100e-6;
  g.mesh_size_edge = 10e-6;
  check_tool_geometry(g, "test");
  const fs::path cache = scratch() / "cache";
  const std::string path = generate_tool_mesh(g, cache.string());
  const auto written = fs::last_write_time(path);
  EXPECT_EQ(generate_tool_mesh(g, cache.string()), path) << "the cache must be hit";
  EXPECT_EQ(fs::last_write_time(path), written);
  const TriangleMesh mesh = read_msh41(path);
  for (const char* group : {"rake", "edge", "flank", "top", "back"})
    EXPECT_GE(mesh.find_group(group), 0) << group;
  double mesh_area = 0, enclosed = 0;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::uint32_t* v = &mesh.triangles[3 * t];
    mesh_area += 0.5 * ((mesh.x[v[1]] - mesh.x[v[0]]) * (mesh.y[v[2]] - mesh.y[v[0]]) -
                        (mesh.x[v[2]] - mesh.x[v[0]]) * (mesh.y[v[1]] - mesh.y[v[0]]));
  }
  for (const auto& e : mesh.boundary)
    enclosed += 0.5 * (mesh.x[e.a] * mesh.y[e.b] - mesh.x[e.b] * mesh.y[e.a]);
  EXPECT_NEAR(enclosed, mesh_area, 1e-12 * mesh_area);
  // Every boundary edge is in a group, and the edge arc is finer than the far edges.
  for (const auto& e : mesh.boundary) EXPECT_GE(e.group, 0);
  const int edge = mesh.find_group("edge"), top = mesh.find_group("top");
  double edge_length = 0, top_length = 0;
  for (const auto& e : mesh.boundary) {
    const double l = std::hypot(mesh.x[e.b] - mesh.x[e.a], mesh.y[e.b] - mesh.y[e.a]);
    if (e.group == edge) edge_length = std::max(edge_length, l);
    if (e.group == top) top_length = std::max(top_length, l);
  }
  EXPECT_LE(edge_length, 1.5 * g.mesh_size_edge);
  EXPECT_GE(top_length, 0.5 * g.mesh_size_far);
}

TEST(ToolMesh, BadGeometryIsRefused) {
  ToolGeometry g;
  g.rake_angle = 40 * std::numbers::pi / 180;
  g.clearance_angle = 45 * std::numbers::pi / 180;
  EXPECT_THROW(check_tool_geometry(g, "scene.toml [tool]"), cosim::InputError);
  ToolGeometry big_radius;
  big_radius.edge_radius = 0.9e-3;
  EXPECT_THROW(check_tool_geometry(big_radius, "scene.toml [tool]"), cosim::InputError);
}
