// The owner's kernels of a loop contact (Solver::LoopContactHook::kernels): the position loop
// with the contact inside it and the contact's passes beside the force loop, each reading the
// step's LoopContactStep::body. Declared here, compiled by the owner with the loop templates.
// Included by the solver's sources and by the owner's kernels (sph_solver/coupled) only.
#pragma once

#include <cstddef>

#include "cosim/core/backend.hpp"
#include "loop_inputs.hpp"
#include "neighbour_lists.hpp"

namespace cosim::sph::detail {

struct LoopContactKernels {
  // Loop A with the contact evaluated for each listed particle at its new position.
  void (*position_loop)(const Backend&, Parameters<double>, Fields<double>, NeighbourLists,
                        PackedRecords<double>, PackedRecords<double>, double*, double*,
                        unsigned long long*, std::size_t, double, unsigned, const void* body);
  // Beside loop B on the side stream: the contact of the listed particles with their loop B
  // update (the loads final at the contact).
  void (*contact_and_force_loop_update)(const Backend& side, Parameters<double>, Fields<double>,
                                        NeighbourLists, PackedRecords<double>,
                                        PackedRecords<double>, const void* body, double*, double*,
                                        double*, unsigned long long*, double, unsigned);
  // Beside loop B on the side stream: the contact alone, with the values loop A left in the
  // records (its loads applied after loop B).
  void (*contact_beside_force_loop)(const Backend& side, const void* body,
                                    PackedRecords<double> after_positions);
};

}  // namespace cosim::sph::detail
