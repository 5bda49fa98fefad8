// Setting up the tool from its configuration: mesh, groups, assembly, interface, probes.
#include "cosim/fem/tool_model.hpp"

#include <spdlog/spdlog.h>

#include <cmath>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/fem/tool_mesh.hpp"

namespace cosim::fem {

LocatedProbe locate_probe(const TriangleMesh& mesh, const std::string& name, double x, double y) {
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::uint32_t* v = &mesh.triangles[3 * t];
    const double x0 = mesh.x[v[0]], y0 = mesh.y[v[0]];
    const double ax = mesh.x[v[1]] - x0, ay = mesh.y[v[1]] - y0;
    const double bx = mesh.x[v[2]] - x0, by = mesh.y[v[2]] - y0;
    const double det = ax * by - ay * bx;
    const double l1 = ((x - x0) * by - (y - y0) * bx) / det;
    const double l2 = (ax * (y - y0) - ay * (x - x0)) / det;
    const double l0 = 1 - l1 - l2;
    const double slack = -1e-9;
    if (l0 >= slack && l1 >= slack && l2 >= slack) return {name, {v[0], v[1], v[2]}, {l0, l1, l2}};
  }
  throw InputError(mesh.source + ": probe '" + name + "' at (" + with_unit(x, "m") + ", " +
                   with_unit(y, "m") + ") lies outside the tool mesh");
}

ToolModel build_tool_model(const FemConfig& config) {
  ToolModel model;
  model.config = config;
  const std::string file =
      config.mesh_file.empty()
          ? generate_tool_mesh(config.geometry,
                               config.mesh_cache.empty() ? default_mesh_cache() : config.mesh_cache)
          : config.mesh_file;
  model.mesh = read_msh41(file);
  auto groups_of = [&](const std::vector<std::string>& names) {
    std::vector<int> groups;
    for (const auto& name : names) groups.push_back(model.mesh.require_group(name));
    return groups;
  };
  const std::vector<int> dirichlet = groups_of(config.dirichlet_groups);
  const std::vector<int> contact = groups_of(config.contact_groups);
  std::vector<ConvectionFace> convection;
  for (const auto& face : config.convection)
    for (int group : groups_of(face.groups))
      convection.push_back({group, face.coefficient, face.ambient_temperature});
  for (const auto& prescribed : config.prescribed_contact) groups_of(prescribed.groups);
  model.system =
      assemble(model.mesh, config.material, dirichlet, config.dirichlet_temperature, convection);
  model.interface = make_interface(model.mesh, model.system.pattern, contact);
  auto& d = model.interface.definition;
  d.initial_position[0] = config.initial_position[0];
  d.initial_position[1] = config.initial_position[1];
  d.velocity[0] = config.velocity[0];
  d.velocity[1] = config.velocity[1];
  d.initial_temperature = config.initial_temperature;
  for (const auto& probe : config.probes)
    model.probes.push_back(locate_probe(model.mesh, probe.name, probe.x, probe.y));
  spdlog::info("tool mesh {}: {} nodes, {} triangles, {} nonzeros, {} boundary segments", file,
               model.mesh.node_count(), model.mesh.triangle_count(),
               model.system.pattern.nonzeros(), model.interface.segment_count());
  return model;
}

coupling::WorkpieceToTool prescribed_interface_data(const ToolModel& model) {
  coupling::WorkpieceToTool data = empty_interface_data(model.interface);
  for (const auto& prescribed : model.config.prescribed_contact)
    for (const auto& name : prescribed.groups)
      add_prescribed_contact(model.mesh, model.interface, model.mesh.require_group(name),
                             prescribed.conductance, prescribed.workpiece_temperature,
                             prescribed.friction_flux, data);
  return data;
}

}  // namespace cosim::fem
