// The tool as a run sets it up from its configuration: the mesh (generated or read), the groups'
// roles resolved, the assembled system, the coupling interface and the located probes.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "cosim/coupling/interface_data.hpp"
#include "cosim/fem/assembly.hpp"
#include "cosim/fem/fem_config.hpp"
#include "cosim/fem/mesh.hpp"

namespace cosim::fem {

// A named point inside the mesh: its triangle's nodes and its barycentric weights.
struct LocatedProbe {
  std::string name;
  std::array<std::uint32_t, 3> nodes{};
  std::array<double, 3> weights{};
  double value(const std::vector<double>& temperature) const {
    return weights[0] * temperature[nodes[0]] + weights[1] * temperature[nodes[1]] +
           weights[2] * temperature[nodes[2]];
  }
};

// The triangle holding (x, y) and the barycentric weights there; InputError naming `name` when
// the point lies outside the mesh.
LocatedProbe locate_probe(const TriangleMesh& mesh, const std::string& name, double x, double y);

struct ToolModel {
  FemConfig config;
  TriangleMesh mesh;
  AssembledSystem system;
  ToolInterface interface;
  std::vector<LocatedProbe> probes;
};

// Meshes (or reads) the tool, resolves every group the configuration names (InputError for a
// missing one), assembles, and builds the interface.
ToolModel build_tool_model(const FemConfig& config);

// The scene's prescribed contact data as a window message (standalone runs).
coupling::WorkpieceToTool prescribed_interface_data(const ToolModel& model);

}  // namespace cosim::fem
