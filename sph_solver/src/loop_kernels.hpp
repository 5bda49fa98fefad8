// The compiled loop variants as kernel pointers (numerics.loop_variant: lean or reference) and
// the GPU threads per particle they run with.
// Included by the solver's own sources only (sph_solver/src).
#pragma once

#include <cstddef>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall_lanes.hpp"
#include "force_loop.hpp"
#include "position_loop.hpp"

namespace cosim::sph::detail {

// The two loops of one compiled variant (a loop contact's kernels are its owner's:
// LoopContactKernels).
template <class Real>
struct LoopKernels {
  void (*position_loop)(const Backend&, Parameters<Real>, Fields<Real>, NeighbourLists,
                        PackedRecords<Real>, PackedRecords<Real>, Real*, Real*, unsigned long long*,
                        std::size_t, Real, unsigned, NoLoopContact);
  void (*force_loop)(const Backend&, Parameters<Real>, Fields<Real>, NeighbourLists,
                     PackedRecords<Real>, PackedRecords<Real>, Real*, Real*, Real*,
                     const std::uint32_t*, unsigned long long*, std::size_t, Real, Real, unsigned);
};

template <class Real, class V>
LoopKernels<Real> kernels_of() {
  return {&position_loop<V, Real, NoLoopContact>, &force_loop<V, Real>};
}

// The loops numerics.loop_variant names: "lean" or "reference" (compiled_loop_variants()).
template <class Real>
LoopKernels<Real> select_loops(const std::string& name) {
  return with_loop_variant(name,
                           [](auto variant) { return kernels_of<Real, decltype(variant)>(); });
}

// Lanes per particle: on the GPU enough that n x lanes threads fill it (about 2^18 threads:
// 132 SMs x 2048), at most 16 (32 lanes leave most idle at ~36 neighbours and spend more on the
// sums); a small problem otherwise leaves most SMs idle and each thread walks ~36 neighbours with
// dependent loads (latency, not bandwidth). Measured on the H200: 4k best at 16, 150k at 2,
// 600k and more at 1.
inline unsigned lanes_for(int requested, std::size_t n, const Backend& backend) {
  if (requested < 0 || (requested != 0 && !is_lane_count(unsigned(requested))))
    throw InputError(
        "sph: lanes_per_particle must be 0 (automatic) or a power of two from 1 to "
        "32, not " +
        std::to_string(requested));
  if (!backend.is_cuda()) return 1;
  if (requested > 0) return unsigned(requested);
  unsigned lanes = 1;
  while (lanes < 16 && double(n) * lanes < double(1u << 18)) lanes *= 2;
  return lanes;
}

}  // namespace cosim::sph::detail
