// How one lane walks its share of a particle's neighbour list in the fused loops: the order in
// which it loads list entries and records, chosen at compile time (Fetch), the summation order
// the same for both (so they give bitwise the same sums).
#pragma once

#include <cstdint>

#include "cosim/core/forall_lanes.hpp"
#include "cosim/core/host_device.hpp"
#include "cosim/sph/particles.hpp"

namespace cosim::sph {

// Fetch = 1: list entry, then the record, then the math (a dependent chain per neighbour).
// Fetch = 0: the next list entry is loaded before the current neighbour's record and math (one
// load round trip off the chain: the list is streamed from memory).
// The group's lane r gets the entries first + r, first + r + lanes, ... below end, in that order:
// body(record) for each.
template <int Fetch, class Real, class Body>
COSIM_HD inline void for_each_neighbour(const PackedRecords<Real>& records,
                                        const std::uint32_t* list, std::uint32_t first,
                                        std::uint32_t end, Lanes lanes, Body& body) {
  static_assert(Fetch == 0 || Fetch == 1, "Fetch: 0 (next index ahead) or 1 (plain)");
  const std::uint32_t begin = first + lanes.rank, stride = lanes.size;
  if constexpr (Fetch == 1) {
    for (std::uint32_t k = begin; k < end; k += stride) body(records.load(list[k]));
  } else {
    if (begin >= end) return;
    std::uint32_t next = list[begin];
    for (std::uint32_t k = begin; k < end; k += stride) {
      const std::uint32_t j = next;
      if (k + stride < end) next = list[k + stride];
      body(records.load(j));
    }
  }
}

}  // namespace cosim::sph
