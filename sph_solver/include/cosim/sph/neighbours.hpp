// Neighbour search: particles sorted by the key of their grid cell (radix sort), cell ranges, and
// from them a Verlet list (CSR) of all pairs closer than the support plus a skin.
#pragma once

#include <cstdint>

#include "cosim/core/device_array.hpp"

namespace cosim::sph {

template <class Real>
struct CellGrid {
  Real min_x = 0, min_y = 0;
  Real cell = 1;  // [m] cell size, at least the list radius
  std::uint32_t nx = 1, ny = 1;
  std::uint32_t cell_count() const { return nx * ny; }
};

template <class Real>
class NeighbourList {
 public:
  NeighbourList(const Backend& backend, CellGrid<Real> grid);

  // Sorts the particles by cell; particles outside the grid get the key cell_count() and go
  // last. Returns how many are inside; first_outside() is then the original index of the first
  // particle outside (or ~0u).
  std::size_t sort(const Real* x, const Real* y, std::size_t n);
  std::uint32_t first_outside() const { return first_outside_; }
  // The permutation of the last sort: sorted slot i holds the particle that was at order()[i].
  const std::uint32_t* order() const { return order_.data(); }

  // Builds the list of the first n (sorted, reordered) particles: for particle i, neighbours
  // neighbours()[offsets()[i] .. offsets()[i+1]) with |x_i - x_j| < radius, j != i.
  void build(const Real* x, const Real* y, std::size_t n, Real radius);
  const std::uint32_t* offsets() const { return offsets_.data(); }
  const std::uint32_t* neighbours() const { return neighbours_.data(); }
  std::size_t pair_count() const { return pairs_; }
  const CellGrid<Real>& grid() const { return grid_; }

 private:
  Backend backend_;
  CellGrid<Real> grid_;
  DeviceArray<std::uint32_t> keys_, order_, cell_start_, cell_end_, offsets_, neighbours_;
  DeviceArray<unsigned long long> info_;
  std::uint32_t first_outside_ = ~0u;
  std::size_t pairs_ = 0;
};

extern template class NeighbourList<float>;
extern template class NeighbourList<double>;

}  // namespace cosim::sph
