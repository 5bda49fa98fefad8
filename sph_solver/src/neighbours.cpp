// Cell keys, radix sort, cell ranges and the Verlet list: one source for CPU and CUDA.
#include "cosim/sph/neighbours.hpp"

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/sph/atomics.hpp"

namespace cosim::sph {

namespace {

// Visits every j != i closer than the radius: the 3 x 3 cells around i's cell in row order,
// j ascending within a cell (the same order on every backend).
template <class Real>
struct CellScan {
  CellGrid<Real> g;
  const std::uint32_t *keys, *start, *end;
  const Real *x, *y;
  Real radius2;
  template <class Visit>
  COSIM_HD void operator()(std::size_t i, Visit&& visit) const {
    const std::uint32_t cx = keys[i] % g.nx, cy = keys[i] / g.nx;
    const std::uint32_t y0 = cy > 0 ? cy - 1 : 0, y1 = cy + 1 < g.ny ? cy + 1 : cy;
    const std::uint32_t x0 = cx > 0 ? cx - 1 : 0, x1 = cx + 1 < g.nx ? cx + 1 : cx;
    for (std::uint32_t yy = y0; yy <= y1; ++yy)
      for (std::uint32_t xx = x0; xx <= x1; ++xx) {
        const std::uint32_t c = yy * g.nx + xx;
        for (std::uint32_t j = start[c]; j < end[c]; ++j) {
          if (j == i) continue;
          const Real dx = x[i] - x[j], dy = y[i] - y[j];
          if (dx * dx + dy * dy < radius2) visit(j);
        }
      }
  }
};

}  // namespace

template <class Real>
NeighbourList<Real>::NeighbourList(const Backend& backend, CellGrid<Real> grid)
    : backend_(backend),
      grid_(grid),
      cell_start_(backend, grid.cell_count()),
      cell_end_(backend, grid.cell_count()),
      info_(backend, 2) {
  if (grid.nx == 0 || grid.ny == 0 || std::uint64_t(grid.nx) * grid.ny >= (1ull << 31))
    throw InputError("sph: neighbour grid of " + std::to_string(grid.nx) + " x " +
                     std::to_string(grid.ny) + " cells is empty or too large: shrink [sph.domain]");
}

template <class Real>
std::size_t NeighbourList<Real>::sort(const Real* x, const Real* y, std::size_t n) {
  if (keys_.size() < n) {
    keys_ = DeviceArray<std::uint32_t>(backend_, n);
    order_ = DeviceArray<std::uint32_t>(backend_, n);
  }
  const CellGrid<Real> g = grid_;
  std::uint32_t* keys = keys_.data();
  std::uint32_t* order = order_.data();
  unsigned long long* info = info_.data();
  const unsigned long long none = ~0ull;
  const unsigned long long init[2] = {none, 0};
  info_.copy_from_host(init);
  forall(backend_, n, [=] COSIM_LAMBDA(std::size_t i) {
    const Real fx = (x[i] - g.min_x) / g.cell, fy = (y[i] - g.min_y) / g.cell;
    // The comparisons also catch NaN positions (every comparison with NaN is false).
    const bool inside = fx >= 0 && fy >= 0 && fx < Real(g.nx) && fy < Real(g.ny);
    if (inside) {
      keys[i] = std::uint32_t(fy) * g.nx + std::uint32_t(fx);
    } else {
      keys[i] = g.nx * g.ny;
      atomic_min(&info[0], i);
    }
    order[i] = std::uint32_t(i);
  });
  int bits = 1;
  while ((1ull << bits) <= grid_.cell_count()) ++bits;
  sort_by_key(backend_, keys, order, n, bits);
  // Count the particles inside: the first sorted slot whose key is the outside key.
  const std::uint32_t outside_key = grid_.cell_count();
  forall(backend_, n, [=] COSIM_LAMBDA(std::size_t i) {
    if (keys[i] == outside_key && (i == 0 || keys[i - 1] != outside_key)) info[1] = n - i;
  });
  unsigned long long result[2];
  info_.copy_to_host(result);
  first_outside_ = result[0] == none ? ~0u : std::uint32_t(result[0]);
  return n - std::size_t(result[1]);
}

template <class Real>
void NeighbourList<Real>::build(const Real* x, const Real* y, std::size_t n, Real radius) {
  if (radius > grid_.cell * Real(1.000001))
    throw InternalError("NeighbourList: radius larger than the cell size");
  cell_start_.set_zero();
  cell_end_.set_zero();
  if (offsets_.size() < n + 1) offsets_ = DeviceArray<std::uint32_t>(backend_, n + 1);
  const std::uint32_t* keys = keys_.data();
  std::uint32_t* start = cell_start_.data();
  std::uint32_t* end = cell_end_.data();
  forall(backend_, n, [=] COSIM_LAMBDA(std::size_t i) {
    if (i == 0 || keys[i] != keys[i - 1]) start[keys[i]] = std::uint32_t(i);
    if (i + 1 == n || keys[i] != keys[i + 1]) end[keys[i]] = std::uint32_t(i + 1);
  });
  const CellGrid<Real> g = grid_;
  const Real radius2 = radius * radius;
  std::uint32_t* offsets = offsets_.data();
  const CellScan<Real> for_each_pair{g, keys, start, end, x, y, radius2};
  forall(backend_, n, [=] COSIM_LAMBDA(std::size_t i) {
    std::uint32_t count = 0;
    for_each_pair(i, [&](std::uint32_t) { ++count; });
    offsets[i] = count;
  });
  forall(backend_, 1, [=] COSIM_LAMBDA(std::size_t) { offsets[n] = 0; });
  exclusive_scan(backend_, offsets, offsets, n + 1);
  std::uint32_t total = 0;
  copy_bytes(&total, MemorySpace::host, offsets + n, memory_space(backend_), sizeof(total),
             backend_);
  pairs_ = total;
  if (neighbours_.size() < total)
    neighbours_ = DeviceArray<std::uint32_t>(backend_, std::size_t(total * 1.2) + 16);
  std::uint32_t* list = neighbours_.data();
  forall(backend_, n, [=] COSIM_LAMBDA(std::size_t i) {
    std::uint32_t slot = offsets[i];
    for_each_pair(i, [&](std::uint32_t j) { list[slot++] = j; });
  });
}

template class NeighbourList<float>;
template class NeighbourList<double>;

}  // namespace cosim::sph
