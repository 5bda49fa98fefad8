// The seven per-segment terms of a window's interface data (WorkpieceToTool), in one order and
// with one set of names for the contact's sums, the FEM's assembly, the codec and the Python wire
// module (tests/protocol/test_interface_terms.py checks the schema and wire.py against this file).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "cosim/core/host_device.hpp"
#include "cosim/coupling/interface_data.hpp"

namespace cosim::coupling {

// Segment s = (a, b) of the tool boundary; phi_a, phi_b the linear weights at a particle's
// projection point (interface_data.hpp has the sums). The order of the wire (schemas/coupling.fbs).
enum SegmentTerm : std::size_t {
  term_contact_matrix_aa,       // H_aa [W/(m K)]: sum hc l_p phi_a phi_a
  term_contact_matrix_ab,       // H_ab [W/(m K)]: sum hc l_p phi_a phi_b
  term_contact_matrix_bb,       // H_bb [W/(m K)]: sum hc l_p phi_b phi_b
  term_weighted_temperature_a,  // F_a [W/m]: sum hc l_p phi_a T_p
  term_weighted_temperature_b,  // F_b [W/m]: sum hc l_p phi_b T_p
  term_friction_heat_a,         // G_a [W/m]: sum beta_fri Q_fri phi_a
  term_friction_heat_b,         // G_b [W/m]: sum beta_fri Q_fri phi_b
  segment_term_count
};

// The names of the terms: WorkpieceToTool's fields, the schema's and the wire module's.
inline constexpr std::array<const char*, segment_term_count> segment_term_names = {
    "contact_matrix_aa",      "contact_matrix_ab", "contact_matrix_bb", "weighted_temperature_a",
    "weighted_temperature_b", "friction_heat_a",   "friction_heat_b"};

// Their units (the window's averages over its length).
inline constexpr std::array<const char*, segment_term_count> segment_term_units = {
    "W/(m K)", "W/(m K)", "W/(m K)", "W/m", "W/m", "W/m", "W/m"};

// The field of WorkpieceToTool that holds each term (one value per segment).
inline constexpr std::array<std::vector<double> WorkpieceToTool::*, segment_term_count>
    segment_term_fields = {
        &WorkpieceToTool::contact_matrix_aa,      &WorkpieceToTool::contact_matrix_ab,
        &WorkpieceToTool::contact_matrix_bb,      &WorkpieceToTool::weighted_temperature_a,
        &WorkpieceToTool::weighted_temperature_b, &WorkpieceToTool::friction_heat_a,
        &WorkpieceToTool::friction_heat_b};

// The contact matrix H's entries may not be negative but for the off-diagonal H_ab.
COSIM_HD inline bool is_contact_matrix_diagonal(std::size_t term) {
  return term == term_contact_matrix_aa || term == term_contact_matrix_bb;
}

// The heat rate [W/m] into the tool through one segment's terms t (segment_term_count values in
// SegmentTerm order) at its nodal temperatures ta, tb [K]: F + G - H T.
COSIM_HD inline double segment_heat_rate(const double* t, double ta, double tb) {
  return (t[term_weighted_temperature_a] + t[term_weighted_temperature_b] +
          t[term_friction_heat_a] + t[term_friction_heat_b]) -
         (t[term_contact_matrix_aa] * ta + t[term_contact_matrix_ab] * tb) -
         (t[term_contact_matrix_ab] * ta + t[term_contact_matrix_bb] * tb);
}

}  // namespace cosim::coupling
