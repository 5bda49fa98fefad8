// How one lane walks its share of a particle's neighbour list in the fused loops: the order in
// which it loads list entries and records, chosen at compile time (Fetch), the summation order
// the same for all (so the choices give bitwise the same sums).
#pragma once

#include <cstdint>

#include "cosim/core/forall_lanes.hpp"
#include "cosim/core/host_device.hpp"
#include "cosim/sph/particles.hpp"

namespace cosim::sph {

// Hint (GPU only): before the walk, the group's lanes issue one L1 prefetch per 32-byte sector of
// the particle's list entries [first, end) (about 5 sectors at 36 entries), so the sectors come
// in parallel instead of one dependent miss every 8 / lanes iterations (the list is streamed:
// ~22 MB at 150k particles, read by both loops).
COSIM_HD inline void prefetch_list(const std::uint32_t* list, std::uint32_t first,
                                   std::uint32_t end, Lanes lanes) {
#if defined(__CUDA_ARCH__)
  for (std::uint32_t k = (first & ~7u) + 8 * lanes.rank; k < end; k += 8 * lanes.size)
    asm volatile("prefetch.global.L1 [%0];" ::"l"(list + k));
#else
  (void)list, (void)first, (void)end, (void)lanes;
#endif
}

// Fetch = 1: list entry, then the record, then the math (a dependent chain per neighbour).
// Fetch = 0: the next list entry is loaded before the current neighbour's record and math.
// Fetch = B >= 2: B list entries, then B records, then the math of each (B neighbours' loads in
// flight at once; the tail is padded with the particle itself, whose r^2 = 0 the body skips).
// Paired: the records' layout (PackedRecords::paired), known at compile time here.
// The group's lane r gets the entries first + r, first + r + lanes, ... below end, in that order:
// body(record) for each.
template <int Fetch, bool Paired, bool Hint, class Real, class Body>
COSIM_HD inline void for_each_neighbour(const PackedRecords<Real>& records,
                                        const std::uint32_t* list, std::uint32_t first,
                                        std::uint32_t end, Lanes lanes, std::uint32_t self,
                                        Body& body) {
  static_assert(Fetch >= 0 && Fetch <= 8, "Fetch: 0 (prefetch), 1 (plain) or a batch size");
  if constexpr (Hint) prefetch_list(list, first, end, lanes);
  const std::uint32_t begin = first + lanes.rank, stride = lanes.size;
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
