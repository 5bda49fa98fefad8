// The tool's triangle mesh: nodes, P1 triangles (counter-clockwise), and the boundary edges named
// by physical groups; read from Gmsh MSH 4.1 and checked (every defect named with its entity).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cosim::fem {

// A boundary edge a -> b, oriented so the mesh interior lies on its left (counter-clockwise).
struct BoundaryEdge {
  std::uint32_t a = 0, b = 0;
  int group = -1;  // index into TriangleMesh::group_names; -1: in no physical group (insulated)
};

struct TriangleMesh {
  std::string source;                    // file name (or a description), for messages
  std::vector<double> x, y;              // [m] node coordinates
  std::vector<std::uint32_t> triangles;  // 3 node indices per triangle, counter-clockwise
  std::vector<std::string> group_names;  // physical curve groups (boundary names)
  // Every edge of the mesh boundary (edges with one triangle), as a chain: counter-clockwise,
  // each loop's edges consecutive, each edge tagged with the physical curve it belongs to.
  std::vector<BoundaryEdge> boundary;

  std::size_t node_count() const { return x.size(); }
  std::size_t triangle_count() const { return triangles.size() / 3; }
  // The index of a physical curve group, or -1.
  int find_group(const std::string& name) const;
  // The index of a group that must exist; InputError naming the mesh and the groups it has.
  int require_group(const std::string& name) const;
};

// Reads an ASCII Gmsh MSH 4.1 file: triangles (type 2) become the mesh, lines (type 1) on curves
// of physical groups name the boundary. Throws cosim::InputError "file: what (entity)" for a
// malformed file, an inverted or degenerate triangle (element tag), a node no triangle uses
// (node tag), a group line that is not on the mesh boundary (element tag and group).
TriangleMesh read_msh41(const std::string& path);

// Builds and checks a mesh from its parts (used by the reader and by generated meshes): orients
// triangles, finds the boundary chain, tags its edges. `group_edges[g]` lists the node pairs of
// group g. Throws cosim::InputError naming the defect.
TriangleMesh make_mesh(std::string source, std::vector<double> x, std::vector<double> y,
                       std::vector<std::uint32_t> triangles, std::vector<std::string> group_names,
                       const std::vector<std::vector<std::uint32_t>>& group_edges,
                       const std::vector<std::size_t>& triangle_tags = {},
                       const std::vector<std::size_t>& node_tags = {});

// A rectangle [0, lx] x [0, ly] cut into nx x ny cells, each split into two right triangles
// (non-obtuse: its stiffness matrix is an M-matrix). Groups "bottom", "right", "top", "left".
// alternate_diagonals: the cells' diagonals alternate (no preferred direction); otherwise all
// run the same way (every interior node then has six triangles and the same lumped mass).
TriangleMesh structured_rectangle(double lx, double ly, int nx, int ny,
                                  bool alternate_diagonals = true);

}  // namespace cosim::fem
