// The neighbours the loops walk (the Verlet list or the near lists, with the near lists' fallback
// flag) and the kernel that takes the near lists from the Verlet list.
// Included by the solver's own sources only (sph_solver/src).
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/host_device.hpp"
#include "cosim/sph/atomics.hpp"

namespace cosim::sph::detail {

// The neighbours the loops walk: particle i's are list[offsets[i] .. ends[i]) (the full Verlet
// list: ends = offsets + 1; the near lists: their own ends and entries, same offsets). With near
// lists, loop A raises `stale` when a particle has moved more than half the near-list margin
// since their refresh (a pair may then be missing from them); from then until the next refresh
// every particle walks the full Verlet list `full_list` (the same sums: the near lists only drop
// pairs beyond the support), so an outrun near list costs speed, never a pair. The lanes of a
// particle decide together (a lane sum of their reads): loop A may raise the flag while another
// group reads it, and lanes walking different lists would miss or repeat pairs.
struct NeighbourLists {
  const std::uint32_t *offsets, *ends, *list;
  const std::uint32_t* full_list = nullptr;  // near lists only
  unsigned long long* stale = nullptr;       // near lists only
  COSIM_HD bool walk_full() const { return stale && flag_raised(stale); }
  COSIM_HD const std::uint32_t* entries(bool full) const { return full ? full_list : list; }
  COSIM_HD std::uint32_t end(std::size_t i, bool full) const {
    return full ? offsets[i + 1] : ends[i];
  }
};

// The near lists: of each particle's Verlet list (radius 2h + skin) the entries closer than
// 2h + margin now (margin = near_margin_over_skin x skin), in the list's order, so the loops'
// sums are bitwise those of the full list while no particle moves more than margin / 2 from here
// (loop A checks it), and the positions they were taken at. On a square lattice at h = 1.5 dx
// with a 0.3 dx skin and margin 0.15 dx that is 28 of the 36 listed pairs: the other 8
// (r = sqrt(10) dx) cost a full iteration each and contribute nothing.
template <class Real>
void refresh_near_lists(const Backend& backend, const Real* x, const Real* y,
                        const std::uint32_t* offsets, const std::uint32_t* list,
                        std::uint32_t* near_list, std::uint32_t* near_end,
                        std::uint32_t* near_count, Real* x_near, Real* y_near, Real near_radius2,
                        std::size_t n) {
  forall(backend, n, [=] COSIM_LAMBDA(std::size_t i) {
    const Real xi = x[i], yi = y[i];
    const std::uint32_t begin = offsets[i], end = offsets[i + 1];
    std::uint32_t at = begin;
    for (std::uint32_t k = begin; k < end; ++k) {
      const std::uint32_t j = list[k];
      const Real dx = xi - x[j], dy = yi - y[j];
      if (dx * dx + dy * dy < near_radius2) near_list[at++] = j;
    }
    near_end[i] = at;
    near_count[i] = at - begin;
    x_near[i] = xi;
    y_near[i] = yi;
  });
}

}  // namespace cosim::sph::detail
