// How one lane walks its share of a particle's neighbour list in the fused loops: the order in
// which it loads list entries and records, chosen at compile time (Fetch), the summation order
// the same for all (so the choices give bitwise the same sums).
#pragma once

#include <cstdint>

#include "cosim/core/host_device.hpp"
#include "cosim/sph/particles.hpp"

namespace cosim::sph {

// Fetch = 1: list entry, then the record, then the math (a dependent chain per neighbour).
// Fetch = 0: the next list entry is loaded before the current neighbour's record and math.
// Fetch = B >= 2: B list entries, then B records, then the math of each (B neighbours' loads in
// flight at once; the tail is padded with the particle itself, whose r^2 = 0 the body skips).
// Paired: the records' layout (PackedRecords::paired), known at compile time here.
// body(record) gets the neighbours begin, begin + stride, ... below end, in that order.
template <int Fetch, bool Paired, class Real, class Body>
COSIM_HD inline void for_each_neighbour(const PackedRecords<Real>& records,
                                        const std::uint32_t* list, std::uint32_t begin,
                                        std::uint32_t end, std::uint32_t stride, std::uint32_t self,
                                        Body& body) {
  static_assert(Fetch >= 0 && Fetch <= 8, "Fetch: 0 (prefetch), 1 (plain) or a batch size");
  if constexpr (Fetch == 1) {
    for (std::uint32_t k = begin; k < end; k += stride)
      body(records.template load_as<Paired>(list[k]));
  } else if constexpr (Fetch == 0) {
    if (begin >= end) return;
    std::uint32_t next = list[begin];
    for (std::uint32_t k = begin; k < end; k += stride) {
      const std::uint32_t j = next;
      if (k + stride < end) next = list[k + stride];
      body(records.template load_as<Paired>(j));
    }
  } else {
    for (std::uint32_t k = begin; k < end; k += Fetch * stride) {
      std::uint32_t j[Fetch];
      for (int u = 0; u < Fetch; ++u) {
        const std::uint32_t at = k + std::uint32_t(u) * stride;
        j[u] = at < end ? list[at] : self;
      }
      PackedParticle<Real> neighbour[Fetch];
      for (int u = 0; u < Fetch; ++u) neighbour[u] = records.template load_as<Paired>(j[u]);
      for (int u = 0; u < Fetch; ++u) body(neighbour[u]);
    }
  }
}

}  // namespace cosim::sph
