// The tool mesh from the scene's tool geometry: a Gmsh .geo script (edge-refined triangles with
// physical groups rake, edge, flank, top, back), meshed by the `gmsh` program and cached by a
// hash of the script and the gmsh version.
#pragma once

#include <string>

namespace cosim::fem {

// Tool geometry in the tool frame: the sharp (unrounded) cutting-edge point at the origin, the
// rake face rising from it (vertical for rake angle 0, facing +x, the cutting direction), the
// flank face running back (-x) and up by the clearance angle. The rounded edge is an arc of
// edge_radius tangent to both faces. The body is closed by a top edge (y = top of the rake face)
// and a back edge (x = end of the flank face), the far edges.
struct ToolGeometry {
  double rake_angle = 0.0;           // [rad], positive: rake face leans back, sharper wedge
  double clearance_angle = 0.19199;  // [rad]
  double edge_radius = 5e-6;         // [m], 0: sharp edge
  double height = 1e-3;              // [m] length of the rake face from the edge point
  double width = 1e-3;               // [m] length of the flank face from the edge point
  double mesh_size_edge = 10e-6;     // [m] element size at the cutting edge
  double mesh_size_far = 100e-6;     // [m] element size far from the edge
  double mesh_grading = 0.25;        // [1] growth of the element size per unit distance
};

// Checks the geometry (wedge angle positive, body closable, sizes ordered); InputError naming
// the quantity. `where` prefixes the message (scene file and table).
void check_tool_geometry(const ToolGeometry& geometry, const std::string& where);

// The Gmsh .geo script of the tool (deterministic text: same geometry, same script).
std::string tool_geo_script(const ToolGeometry& geometry);

// The path of the tool's MSH 4.1 mesh in `cache_dir`, running gmsh when it is not cached yet.
// Throws InputError when gmsh is missing or fails (with the path of its log).
std::string generate_tool_mesh(const ToolGeometry& geometry, const std::string& cache_dir);

// The default cache folder: $COSIM_MESH_CACHE, else $XDG_CACHE_HOME/cosim/tool-meshes, else
// $HOME/.cache/cosim/tool-meshes, else /tmp/cosim-tool-meshes.
std::string default_mesh_cache();

}  // namespace cosim::fem
