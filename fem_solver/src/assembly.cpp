// P1 element matrices (capacity, conductivity, edge terms) summed into CSR; the interface map.
#include "cosim/fem/assembly.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::fem {

std::int32_t CsrPattern::position(std::uint32_t i, std::uint32_t j) const {
  const auto begin = column.begin() + row_start[i], end = column.begin() + row_start[i + 1];
  const auto it = std::lower_bound(begin, end, std::int32_t(j));
  if (it == end || *it != std::int32_t(j))
    throw InternalError("CSR entry (" + std::to_string(i) + ", " + std::to_string(j) +
                        ") not in the pattern");
  return std::int32_t(it - column.begin());
}

namespace {

CsrPattern pattern_of(const TriangleMesh& mesh) {
  std::vector<std::set<std::int32_t>> rows(mesh.node_count());
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        rows[mesh.triangles[3 * t + a]].insert(std::int32_t(mesh.triangles[3 * t + b]));
  CsrPattern pattern;
  pattern.row_start.push_back(0);
  for (const auto& row : rows) {
    pattern.column.insert(pattern.column.end(), row.begin(), row.end());
    pattern.row_start.push_back(std::int32_t(pattern.column.size()));
  }
  return pattern;
}

// Adds the 2x2 edge mass c * [[1/3, 1/6], [1/6, 1/3]] * length of edge (a, b).
void add_edge_mass(const CsrPattern& p, std::vector<double>& values, std::uint32_t a,
                   std::uint32_t b, double c_times_length) {
  values[p.position(a, a)] += c_times_length / 3;
  values[p.position(b, b)] += c_times_length / 3;
  values[p.position(a, b)] += c_times_length / 6;
  values[p.position(b, a)] += c_times_length / 6;
}

double edge_length(const TriangleMesh& mesh, std::uint32_t a, std::uint32_t b) {
  return std::hypot(mesh.x[b] - mesh.x[a], mesh.y[b] - mesh.y[a]);
}

}  // namespace

AssembledSystem assemble(const TriangleMesh& mesh, const ThermalMaterial& material,
                         const std::vector<int>& dirichlet_groups, double dirichlet_temperature,
                         const std::vector<ConvectionFace>& convection) {
  AssembledSystem s;
  s.pattern = pattern_of(mesh);
  const std::size_t nnz = s.pattern.nonzeros(), n = mesh.node_count();
  s.stiffness.assign(nnz, 0.0);
  s.consistent_mass.assign(nnz, 0.0);
  s.convection.assign(nnz, 0.0);
  s.lumped_mass.assign(n, 0.0);
  s.convection_load.assign(n, 0.0);
  s.dirichlet.assign(n, 0);
  s.dirichlet_temperature.assign(n, dirichlet_temperature);
  const double capacity = material.density * material.specific_heat;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::uint32_t* v = &mesh.triangles[3 * t];
    // grad phi_k = (b_k, c_k) / (2 area), b_k = y_{k+1} - y_{k+2}, c_k = x_{k+2} - x_{k+1}.
    double b[3], c[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t n1 = v[(k + 1) % 3], n2 = v[(k + 2) % 3];
      b[k] = mesh.y[n1] - mesh.y[n2];
      c[k] = mesh.x[n2] - mesh.x[n1];
    }
    const double area = 0.5 * (b[0] * c[1] - b[1] * c[0]);
    for (int i = 0; i < 3; ++i) {
      s.lumped_mass[v[i]] += capacity * area / 3;
      for (int j = 0; j < 3; ++j) {
        const std::int32_t p = s.pattern.position(v[i], v[j]);
        s.stiffness[p] += material.conductivity * (b[i] * b[j] + c[i] * c[j]) / (4 * area);
        s.consistent_mass[p] += capacity * area * (i == j ? 2.0 : 1.0) / 12;
      }
    }
  }
  for (const BoundaryEdge& e : mesh.boundary) {
    if (std::find(dirichlet_groups.begin(), dirichlet_groups.end(), e.group) !=
        dirichlet_groups.end())
      s.dirichlet[e.a] = s.dirichlet[e.b] = 1;
    for (const ConvectionFace& face : convection)
      if (face.group == e.group) {
        const double length = edge_length(mesh, e.a, e.b);
        add_edge_mass(s.pattern, s.convection, e.a, e.b, face.coefficient * length);
        s.convection_load[e.a] += face.coefficient * face.ambient_temperature * length / 2;
        s.convection_load[e.b] += face.coefficient * face.ambient_temperature * length / 2;
      }
  }
  return s;
}

ToolInterface make_interface(const TriangleMesh& mesh, const CsrPattern& pattern,
                             const std::vector<int>& contact_groups) {
  ToolInterface in;
  std::map<std::uint32_t, std::uint32_t> interface_index;  // mesh node -> interface node
  for (const BoundaryEdge& e : mesh.boundary)
    for (std::uint32_t node : {e.a, e.b})
      if (interface_index.emplace(node, std::uint32_t(in.boundary_node.size())).second)
        in.boundary_node.push_back(node);
  auto& d = in.definition;
  for (std::uint32_t node : in.boundary_node) {
    d.node_ids.push_back(node);
    d.node_x.push_back(mesh.x[node]);
    d.node_y.push_back(mesh.y[node]);
  }
  std::map<std::int32_t, std::vector<std::int32_t>> terms_at;  // CSR position -> term indices
  std::vector<std::vector<std::int32_t>> loads_at(in.boundary_node.size());
  for (std::size_t s = 0; s < mesh.boundary.size(); ++s) {
    const BoundaryEdge& e = mesh.boundary[s];
    in.segment_a.push_back(e.a);
    in.segment_b.push_back(e.b);
    d.segment_nodes.push_back(interface_index.at(e.a));
    d.segment_nodes.push_back(interface_index.at(e.b));
    const bool contact =
        std::find(contact_groups.begin(), contact_groups.end(), e.group) != contact_groups.end();
    d.segment_may_contact.push_back(contact ? 1 : 0);
    const auto term = [base = std::int32_t(s * segment_term_count)](coupling::SegmentTerm t) {
      return base + std::int32_t(t);
    };
    using namespace coupling;
    terms_at[pattern.position(e.a, e.a)].push_back(term(term_contact_matrix_aa));
    terms_at[pattern.position(e.a, e.b)].push_back(term(term_contact_matrix_ab));
    terms_at[pattern.position(e.b, e.a)].push_back(term(term_contact_matrix_ab));
    terms_at[pattern.position(e.b, e.b)].push_back(term(term_contact_matrix_bb));
    for (SegmentTerm t : {term_weighted_temperature_a, term_friction_heat_a})
      loads_at[interface_index.at(e.a)].push_back(term(t));
    for (SegmentTerm t : {term_weighted_temperature_b, term_friction_heat_b})
      loads_at[interface_index.at(e.b)].push_back(term(t));
  }
  in.term_start.push_back(0);
  for (const auto& [position, terms] : terms_at) {
    in.contact_position.push_back(position);
    in.term_index.insert(in.term_index.end(), terms.begin(), terms.end());
    in.term_start.push_back(std::int32_t(in.term_index.size()));
  }
  in.load_start.push_back(0);
  for (const auto& loads : loads_at) {
    in.load_index.insert(in.load_index.end(), loads.begin(), loads.end());
    in.load_start.push_back(std::int32_t(in.load_index.size()));
  }
  return in;
}

coupling::WorkpieceToTool empty_interface_data(const ToolInterface& interface) {
  coupling::WorkpieceToTool data;
  const std::size_t n = interface.segment_count();
  for (auto field : coupling::segment_term_fields) (data.*field).assign(n, 0.0);
  return data;
}

std::vector<double> pack_segment_terms(std::size_t segment_count,
                                       const coupling::WorkpieceToTool& data) {
  const std::size_t n = segment_count;
  std::vector<double> terms(n * segment_term_count);
  for (std::size_t f = 0; f < segment_term_count; ++f) {
    const std::vector<double>& field = data.*coupling::segment_term_fields[f];
    const char* const name = coupling::segment_term_names[f];
    if (field.size() != n)
      throw PartnerError("interface data of window " + std::to_string(data.window_index) +
                         ": field " + name + " has " + std::to_string(field.size()) +
                         " values for " + std::to_string(n) + " segments");
    for (std::size_t s = 0; s < n; ++s) {
      const double value = field[s];
      if (!std::isfinite(value) || (coupling::is_contact_matrix_diagonal(f) && value < 0))
        throw PartnerError("interface data of window " + std::to_string(data.window_index) +
                           ": field " + name + "[" + std::to_string(s) +
                           "] = " + with_unit(value, coupling::segment_term_units[f], 6) +
                           " is not finite or a negative diagonal entry of the contact matrix");
      terms[s * segment_term_count + f] = value;
    }
  }
  return terms;
}

void add_prescribed_contact(const TriangleMesh& mesh, const ToolInterface& interface, int group,
                            double hc, double workpiece_temperature, double friction_flux,
                            coupling::WorkpieceToTool& data) {
  for (std::size_t s = 0; s < interface.segment_count(); ++s) {
    if (mesh.boundary[s].group != group) continue;
    const double length = edge_length(mesh, interface.segment_a[s], interface.segment_b[s]);
    data.contact_matrix_aa[s] += hc * length / 3;
    data.contact_matrix_ab[s] += hc * length / 6;
    data.contact_matrix_bb[s] += hc * length / 3;
    data.weighted_temperature_a[s] += hc * workpiece_temperature * length / 2;
    data.weighted_temperature_b[s] += hc * workpiece_temperature * length / 2;
    data.friction_heat_a[s] += friction_flux * length / 2;
    data.friction_heat_b[s] += friction_flux * length / 2;
  }
}

}  // namespace cosim::fem
