// Assembly of the P1 heat equation on the tool mesh, on the host, once: the CSR pattern, the
// capacity matrix M (consistent and lumped), the conductivity K, convection faces, Dirichlet
// nodes; and the map from the interface data (per boundary segment) onto the contact rows.
#pragma once

#include <cstdint>
#include <vector>

#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "cosim/coupling/interface_terms.hpp"
#include "cosim/fem/mesh.hpp"

namespace cosim::fem {

// The heat-conduction properties of the tool (constant in this model).
struct ThermalMaterial {
  double density = *keys::tool_material::density.fallback;              // [kg/m3]
  double specific_heat = *keys::tool_material::specific_heat.fallback;  // [J/(kg K)]
  double conductivity = *keys::tool_material::conductivity.fallback;    // [W/(m K)]
};

// -k dT/dn = coefficient (T - ambient_temperature) on the edges of one physical group.
struct ConvectionFace {
  int group = -1;
  double coefficient = 0;          // [W/(m2 K)]
  double ambient_temperature = 0;  // [K]
};

// Compressed sparse rows: row i's entries are column[row_start[i] .. row_start[i+1]).
struct CsrPattern {
  std::vector<std::int32_t> row_start;
  std::vector<std::int32_t> column;  // sorted within each row
  std::size_t rows() const { return row_start.empty() ? 0 : row_start.size() - 1; }
  std::size_t nonzeros() const { return column.size(); }
  // The position of entry (i, j); InternalError if it is not in the pattern.
  std::int32_t position(std::uint32_t i, std::uint32_t j) const;
};

// Everything that does not change during a run. Matrix values follow `pattern`.
struct AssembledSystem {
  CsrPattern pattern;
  std::vector<double> stiffness;              // K [W/(m K)]
  std::vector<double> consistent_mass;        // M = int rho cp phi_a phi_b [J/(m K)]
  std::vector<double> lumped_mass;            // row sums of M, per node [J/(m K)]
  std::vector<double> convection;             // int h phi_a phi_b over convection faces [W/(m K)]
  std::vector<double> convection_load;        // int h T_inf phi_a, per node [W/m]
  std::vector<std::uint8_t> dirichlet;        // 1: node held at dirichlet_temperature
  std::vector<double> dirichlet_temperature;  // [K], per node (used where dirichlet is 1)
};

AssembledSystem assemble(const TriangleMesh& mesh, const ThermalMaterial& material,
                         const std::vector<int>& dirichlet_groups, double dirichlet_temperature,
                         const std::vector<ConvectionFace>& convection);

// The tool boundary as the coupling sees it, and where each segment's terms land in the CSR
// arrays. Segment s of the definition is mesh.boundary[s].
struct ToolInterface {
  coupling::InterfaceDefinition definition;
  std::vector<std::uint32_t> boundary_node;         // mesh node of interface node k
  std::vector<std::uint32_t> segment_a, segment_b;  // mesh nodes of segment s
  // Gather map for H: contact_position[c] is a CSR position; its value is the sum of
  // segment_terms[term_index[t]] for t in [term_start[c], term_start[c+1]).
  std::vector<std::int32_t> contact_position, term_start, term_index;
  // Gather map for the loads F + G on interface node k: sum of segment_terms[load_index[t]] for t
  // in [load_start[k], load_start[k+1]).
  std::vector<std::int32_t> load_start, load_index;
  std::size_t segment_count() const { return segment_a.size(); }
};

// The per-segment terms packed as the gather maps read them: coupling::segment_term_count per
// segment, in coupling::SegmentTerm order (cosim/coupling/interface_terms.hpp).
using coupling::segment_term_count;

// Builds the interface; `contact_groups` are the groups whose segments may touch the workpiece.
ToolInterface make_interface(const TriangleMesh& mesh, const CsrPattern& pattern,
                             const std::vector<int>& contact_groups);

// Packs a message's arrays into segment terms, checking them: lengths equal to the segment
// count, finite values, the contact matrix's diagonal entries aa and bb >= 0 (PartnerError
// naming field and segment).
std::vector<double> pack_segment_terms(std::size_t segment_count,
                                       const coupling::WorkpieceToTool& data);

// Prescribed contact data for standalone runs: on the edges of `group`, conductance hc
// [W/(m2 K)] to a workpiece at `workpiece_temperature` [K], and a friction heat flux
// `friction_flux` [W/m2] into the tool, integrated exactly with the P1 shape functions.
void add_prescribed_contact(const TriangleMesh& mesh, const ToolInterface& interface, int group,
                            double hc, double workpiece_temperature, double friction_flux,
                            coupling::WorkpieceToTool& data);

// An all-zero message of the right sizes for the interface.
coupling::WorkpieceToTool empty_interface_data(const ToolInterface& interface);

}  // namespace cosim::fem
