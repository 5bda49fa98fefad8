// The interface data model shared by both solvers: the tool boundary that the FEM side defines,
// and what crosses each coupling window in each direction. Plain host data, SI units, per unit
// depth (2D). The wire encoding of these is in schemas/coupling.fbs; this file is the meaning.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cosim::coupling {

// The tool's boundary as the FEM side sends it once, after the handshake. Boundary node k has
// FEM node id node_ids[k] and coordinates (node_x[k], node_y[k]) in the tool frame [m].
// Segment s joins boundary nodes segment_nodes[2s] -> segment_nodes[2s+1] (indices into the
// boundary node arrays), ordered so that the tool's interior lies on the left (counter-clockwise
// boundary): the outward normal of a segment (dx, dy) is (dy, -dx) / length.
struct InterfaceDefinition {
  std::vector<std::uint32_t> node_ids;
  std::vector<double> node_x;                     // [m], tool frame
  std::vector<double> node_y;                     // [m], tool frame
  std::vector<std::uint32_t> segment_nodes;       // 2 per segment
  std::vector<std::uint8_t> segment_may_contact;  // 1: rake, flank or edge arc; 0: elsewhere
  double initial_position[2] = {0, 0};            // [m] tool-frame origin in the workpiece frame
  double velocity[2] = {0, 0};                    // [m/s] tool velocity in the workpiece frame
  double initial_temperature = 300.0;             // [K] tool temperature at t = 0

  std::size_t node_count() const { return node_ids.size(); }
  std::size_t segment_count() const { return segment_nodes.size() / 2; }
};

// SPH -> FEM, once per window: what the particles in contact put on each boundary segment,
// averaged over the window (sub-cycling). With a particle p in contact with segment s = (a, b)
// at the projection point xi (linear weights phi_a, phi_b), contact length l_p and contact
// conductance hc [W/(m2 K)]:
//   contact_matrix_aa[s] += hc l_p phi_a phi_a   [W/(m K)]   (the FEM's contact matrix H,
//   contact_matrix_ab[s] += hc l_p phi_a phi_b               its entries H_aa, H_ab = H_ba,
//   contact_matrix_bb[s] += hc l_p phi_b phi_b               H_bb on segment s)
//   weighted_temperature_a[s] += hc l_p phi_a T_p [W/m]      (the load F)
//   friction_heat_a[s] += beta_fri Q_fri phi_a    [W/m]      (the load G)
// so the heat into the tool, H-terms against the tool's own nodal temperatures, equals what the
// particles lose, to round-off.
struct WorkpieceToTool {
  std::uint64_t window_index = 0;    // 0, 1, 2, ... (must be the next one)
  double start_time = 0;             // [s]
  double length = 0;                 // [s] window length
  double tool_position[2] = {0, 0};  // [m] tool-frame origin at the window's end
  // [W/(m K)] per segment: the segment's entries of the contact matrix H
  std::vector<double> contact_matrix_aa, contact_matrix_ab, contact_matrix_bb;
  std::vector<double> weighted_temperature_a, weighted_temperature_b;  // [W/m] per segment
  std::vector<double> friction_heat_a, friction_heat_b;                // [W/m] per segment
  double heat_out_of_workpiece = 0;  // [J/m] conduction heat the particles lost in the window
  double friction_heat_to_tool = 0;  // [J/m] friction heat given to the tool in the window
};

// What the tool side receives between its windows (ToolSession::receive_window, the window
// scheme's WorkpieceLink::receive).
struct ToolEvent {
  enum class Kind { window, checkpoint, finish } kind = Kind::window;
  WorkpieceToTool window;          // kind == window
  std::uint64_t window_index = 0;  // the window's index, or the next window for checkpoint/finish
};

// FEM -> SPH, once per window: the tool boundary at the window's end, and the tool's energy books.
struct ToolToWorkpiece {
  std::uint64_t window_index = 0;
  std::vector<double> boundary_temperature;  // [K] per boundary node, at the window's end
  double heat_into_tool = 0;        // [J/m] conduction + friction heat the tool took in the window
  double tool_internal_energy = 0;  // [J/m] int rho cp (T - T_ref) over the tool, T_ref = 0 K
};

}  // namespace cosim::coupling
