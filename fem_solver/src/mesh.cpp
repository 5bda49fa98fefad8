// Mesh checks and topology: triangle orientation and quality, unused nodes, the boundary chain
// and its physical groups; and a structured rectangle for verification cases.
#include "cosim/fem/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::fem {

int TriangleMesh::find_group(const std::string& name) const {
  for (std::size_t g = 0; g < group_names.size(); ++g)
    if (group_names[g] == name) return int(g);
  return -1;
}

int TriangleMesh::require_group(const std::string& name) const {
  const int g = find_group(name);
  if (g >= 0) return g;
  std::string have;
  for (const auto& n : group_names) have += (have.empty() ? "'" : ", '") + n + "'";
  throw InputError(source + ": mesh has no physical curve group '" + name +
                   "' (it has: " + (have.empty() ? "none" : have) + ")");
}

TriangleMesh make_mesh(std::string source, std::vector<double> x, std::vector<double> y,
                       std::vector<std::uint32_t> triangles, std::vector<std::string> group_names,
                       const std::vector<std::vector<std::uint32_t>>& group_edges,
                       const std::vector<std::size_t>& triangle_tags,
                       const std::vector<std::size_t>& node_tags) {
  TriangleMesh mesh;
  mesh.source = std::move(source);
  const std::size_t nodes = x.size();
  const std::size_t count = triangles.size() / 3;
  auto node_name = [&](std::uint32_t i) {
    return "node " + std::to_string(node_tags.empty() ? i + 1 : node_tags[i]);
  };
  auto triangle_name = [&](std::size_t t) {
    return "triangle element " + std::to_string(triangle_tags.empty() ? t + 1 : triangle_tags[t]);
  };
  if (y.size() != nodes || triangles.size() % 3 != 0)
    throw InternalError(mesh.source + ": inconsistent mesh arrays");
  if (count == 0) throw InputError(mesh.source + ": mesh has no triangles");

  std::vector<std::uint32_t> uses(nodes, 0);
  // Edge (min, max) -> (number of triangles, the edge as the triangle runs it).
  std::map<std::pair<std::uint32_t, std::uint32_t>,
           std::pair<int, std::pair<std::uint32_t, std::uint32_t>>>
      edges;
  for (std::size_t t = 0; t < count; ++t) {
    const std::uint32_t* v = &triangles[3 * t];
    for (int k = 0; k < 3; ++k)
      if (v[k] >= nodes)
        throw InputError(mesh.source + ": " + triangle_name(t) +
                         " refers to a node that does not exist");
    const double ax = x[v[1]] - x[v[0]], ay = y[v[1]] - y[v[0]];
    const double bx = x[v[2]] - x[v[0]], by = y[v[2]] - y[v[0]];
    const double cx = x[v[2]] - x[v[1]], cy = y[v[2]] - y[v[1]];
    const double area = 0.5 * (ax * by - ay * bx);
    const double longest = std::max({ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy});
    if (!(std::abs(area) > 1e-10 * longest))
      throw InputError(mesh.source + ": " + triangle_name(t) + " is degenerate (area " +
                       with_unit(area, "m2") + " for a longest edge of " +
                       with_unit(std::sqrt(longest), "m") + ")");
    if (area < 0)
      throw InputError(mesh.source + ": " + triangle_name(t) +
                       " is inverted (clockwise; its nodes must run counter-clockwise)");
    for (int k = 0; k < 3; ++k) {
      ++uses[v[k]];
      const std::uint32_t a = v[k], b = v[(k + 1) % 3];
      auto& entry = edges[{std::min(a, b), std::max(a, b)}];
      ++entry.first;
      entry.second = {a, b};
      if (entry.first > 2)
        throw InputError(mesh.source + ": the edge between " + node_name(a) + " and " +
                         node_name(b) + " belongs to more than two triangles (" + triangle_name(t) +
                         ")");
    }
  }
  for (std::uint32_t i = 0; i < nodes; ++i)
    if (uses[i] == 0)
      throw InputError(mesh.source + ": " + node_name(i) + " is used by no triangle");

  // Boundary edges, keyed by their first node (a boundary of a manifold mesh leaves each node
  // once).
  std::map<std::uint32_t, std::pair<std::uint32_t, int>> next;  // a -> (b, group)
  for (const auto& [key, entry] : edges)
    if (entry.first == 1) {
      const auto [a, b] = entry.second;
      if (!next.emplace(a, std::make_pair(b, -1)).second)
        throw InputError(mesh.source + ": the boundary passes twice through " + node_name(a) +
                         " (the mesh is pinched there)");
    }
  for (std::size_t g = 0; g < group_edges.size(); ++g) {
    const auto& pairs = group_edges[g];
    for (std::size_t e = 0; e + 1 < pairs.size(); e += 2) {
      const std::uint32_t a = pairs[e], b = pairs[e + 1];
      auto edge = edges.find({std::min(a, b), std::max(a, b)});
      if (edge == edges.end() || edge->second.first != 1)
        throw InputError(mesh.source + ": the line between " + node_name(a) + " and " +
                         node_name(b) + " of group '" + group_names[g] +
                         "' is not an edge of the mesh boundary");
      auto& slot = next.at(edge->second.second.first);
      if (slot.second >= 0 && slot.second != int(g))
        throw InputError(mesh.source + ": the boundary edge between " + node_name(a) + " and " +
                         node_name(b) + " is in two groups, '" + group_names[slot.second] +
                         "' and '" + group_names[g] + "'");
      slot.second = int(g);
    }
  }
  // Chain the boundary into loops; each loop starts where a group begins, when it has one.
  std::map<std::uint32_t, bool> visited;
  auto start_of_loop = [&](std::uint32_t a) {
    std::uint32_t s = a;
    for (std::uint32_t c = a;;) {
      const auto& [b, group] = next.at(c);
      if (b == a) break;
      if (next.at(b).second != group) {
        s = b;
        break;
      }
      c = b;
    }
    return s;
  };
  for (const auto& [first, unused] : next) {
    if (visited[first]) continue;
    const std::uint32_t start = start_of_loop(first);
    std::uint32_t a = start;
    do {
      const auto it = next.find(a);
      if (it == next.end())
        throw InputError(mesh.source + ": the boundary is not closed at " + node_name(a));
      visited[a] = true;
      mesh.boundary.push_back({a, it->second.first, it->second.second});
      a = it->second.first;
    } while (a != start);
  }
  mesh.x = std::move(x);
  mesh.y = std::move(y);
  mesh.triangles = std::move(triangles);
  mesh.group_names = std::move(group_names);
  return mesh;
}

TriangleMesh structured_rectangle(double lx, double ly, int nx, int ny, bool alternate_diagonals) {
  std::vector<double> x, y;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      x.push_back(lx * i / nx);
      y.push_back(ly * j / ny);
    }
  auto id = [nx](int i, int j) { return std::uint32_t(j * (nx + 1) + i); };
  std::vector<std::uint32_t> triangles;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      // Alternate the diagonal so the mesh has no preferred direction.
      if (!alternate_diagonals || (i + j) % 2 == 0) {
        triangles.insert(triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        triangles.insert(triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        triangles.insert(triangles.end(), {id(i, j), id(i + 1, j), id(i, j + 1)});
        triangles.insert(triangles.end(), {id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  std::vector<std::vector<std::uint32_t>> groups(4);
  for (int i = 0; i < nx; ++i) {
    groups[0].insert(groups[0].end(), {id(i, 0), id(i + 1, 0)});
    groups[2].insert(groups[2].end(), {id(i + 1, ny), id(i, ny)});
  }
  for (int j = 0; j < ny; ++j) {
    groups[1].insert(groups[1].end(), {id(nx, j), id(nx, j + 1)});
    groups[3].insert(groups[3].end(), {id(0, j + 1), id(0, j)});
  }
  return make_mesh("structured rectangle " + std::to_string(nx) + "x" + std::to_string(ny),
                   std::move(x), std::move(y), std::move(triangles),
                   {"bottom", "right", "top", "left"}, groups);
}

}  // namespace cosim::fem
