// The tiled symmetric mat-vec (symmetric_tiles.hpp): host packing, the tile products with their
// fused dot products (one launch), the fixed-order row sums (one launch); one source for CPU and
// CUDA (forall_lanes, forall).
#include "cosim/fem/symmetric_tiles.hpp"

#include <cmath>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/forall_lanes.hpp"

// Full unrolling in device code (register arrays indexed by compile-time indices only).
#if defined(__CUDA_ARCH__)
#define COSIM_FEM_UNROLL _Pragma("unroll")
#else
#define COSIM_FEM_UNROLL
#endif

namespace cosim::fem {

namespace {

std::size_t blocks_of(std::size_t n, std::size_t edge) { return (n + edge - 1) / edge; }

// Tile t's row block: the largest I with tile_index(I, I) <= t (a closed-form guess from the
// quadratic, then corrected by whole steps against rounding).
COSIM_HD inline std::size_t tile_row_block(const SymmetricTiles& A, std::size_t t) {
  const double m = 2.0 * double(A.blocks) + 1.0;
  const double guess = 0.5 * (m - sqrt(fmax(m * m - 8.0 * double(t), 0.0)));
  std::size_t I = guess > 0 ? std::size_t(guess) : 0;
  if (I >= A.blocks) I = A.blocks - 1;
  while (I > 0 && A.tile_index(I, I) > t) --I;
  while (I + 1 < A.blocks && A.tile_index(I + 1, I + 1) <= t) ++I;
  return I;
}

// One halving step of a reduce-scatter over a group of LaneCount lanes (GPU): `low` and `high` are
// a lane's values of two rows that differ only in bit Offset; the lane keeps the row whose bit
// Offset matches its own rank, adding the partner's (lane rank ^ Offset) value of it.
template <unsigned Offset, unsigned LaneCount>
COSIM_HD inline double keep_half(double low, double high, const Lanes& group) {
#if defined(__CUDA_ARCH__)
  const bool upper = (group.rank & Offset) != 0;
  return (upper ? high : low) +
         __shfl_xor_sync(group.mask, upper ? low : high, int(Offset), int(LaneCount));
#else
  (void)high;
  (void)group;
  return low;  // (not called on the CPU: a group of one lane has nothing to exchange)
#endif
}

// The rest of the reduce-scatter from offset Offset down: value[0 .. Live) holds, in order, the
// rows still shared with the lanes that agree with this one above bit Offset; afterwards lane l
// holds in value[q] the group's sum for row q * LaneCount + l. Recursive halving: each step keeps
// the rows whose bit Offset matches the lane's and sends the others to lane rank ^ Offset.
// Compile-time indices throughout, so the values stay in registers.
template <unsigned Live, unsigned Offset, unsigned LaneCount, unsigned Rows>
COSIM_HD inline void scatter_halves(double (&value)[Rows], const Lanes& group) {
  if constexpr (Offset >= 1) {
    COSIM_FEM_UNROLL
    for (unsigned j = 0; j < Live / 2; ++j) {
      const unsigned low = (j / Offset) * 2 * Offset + j % Offset;  // >= j: read before written
      value[j] = keep_half<Offset, LaneCount>(value[low], value[low + Offset], group);
    }
    scatter_halves<Live / 2, Offset / 2, LaneCount>(value, group);
  }
}

// Work items 0 .. max_rows - 1 are the fused dot products (long, so started first), then one per
// tile. A group of Lanes holds a tile's columns: lane `rank` the columns rank + m * lanes. Per row
// r it sums A[r][c] b_J[c] over its columns (then a reduce-scatter over the group gives A_IJ b_J,
// to row block I), and keeps A[r][c] b_I[r] summed over r for its columns (A_IJ^T b_I, to row
// block J) in registers, no exchange needed. Rows read as whole (coalesced), writes coalesced.
template <unsigned Edge>
void tile_products(const Backend& backend, SymmetricTiles A, const double* b, double* partial,
                   FusedRows fused) {
  constexpr unsigned lanes = Edge < 32 ? Edge : 32;
  // Edge 16: at most 128 registers, two blocks of 256 per SM (ptxas: no spill); larger edges
  // keep all their rows' loads in registers (one block per SM).
  constexpr unsigned min_blocks = Edge <= 16 ? 2 : 1;
  const std::size_t n = A.n;
  forall_lanes<min_blocks>(
      backend, fused.max_rows + A.tile_count(), lanes,
      [=] COSIM_LAMBDA(std::size_t item, Lanes group) {
        if (item < fused.max_rows) {
          if (item >= std::size_t(fused.count[0])) return;  // the whole group leaves together
          // Four independent sums per lane, so that four loads are in flight.
          const double* row = fused.rows + item * n;
          const std::size_t step = group.size;
          double sum[4] = {0, 0, 0, 0};
          std::size_t j = group.rank;
          for (; j + 3 * step < n; j += 4 * step)
            for (unsigned u = 0; u < 4; ++u) sum[u] += row[j + u * step] * b[j + u * step];
          for (; j < n; j += step) sum[0] += row[j] * b[j];
          const double total = group.sum((sum[0] + sum[1]) + (sum[2] + sum[3]));
          if (group.leader()) fused.out[item] = total;
          return;
        }
#if defined(__CUDA_ARCH__)
        constexpr unsigned group_lanes = lanes;  // group.size == lanes
#else
        constexpr unsigned group_lanes = 1;  // a group is one thread on the CPU
#endif
        constexpr unsigned per_lane = Edge / group_lanes;  // columns (and rows after) per lane
        const std::size_t t = item - fused.max_rows, I = tile_row_block(A, t),
                          J = I + (t - A.tile_index(I, I));
        const double* tile = A.values + t * Edge * Edge;
        const std::size_t row0 = I * Edge, column0 = J * Edge;
        double b_column[per_lane], transposed[per_lane];
        COSIM_FEM_UNROLL
        for (unsigned m = 0; m < per_lane; ++m) {
          const std::size_t j = column0 + group.rank + m * group_lanes;
          b_column[m] = j < n ? b[j] : 0.0;
          transposed[m] = 0;
        }
        // Row r: its share of (A_IJ b_J)[r] on this lane; A_IJ^T b_I accumulated on the way.
        auto row_product = [&](unsigned r) {
          const double b_row = row0 + r < n ? b[row0 + r] : 0.0;
          double sum = 0;
          COSIM_FEM_UNROLL
          for (unsigned m = 0; m < per_lane; ++m) {
            const double a = tile[r * Edge + group.rank + m * group_lanes];
            sum += a * b_column[m];
            transposed[m] += a * b_row;
          }
          return sum;
        };
        // The reduce-scatter's first step is taken as the row pairs come (rows low and
        // low + first), so only half the rows' sums are live at once.
        constexpr unsigned first = group_lanes > 1 ? group_lanes / 2 : 1;
        constexpr unsigned live = group_lanes > 1 ? Edge / 2 : Edge;
        double row_sum[live];
        COSIM_FEM_UNROLL
        for (unsigned j = 0; j < live; ++j) {
          if constexpr (group_lanes > 1) {
            const unsigned low = (j / first) * 2 * first + j % first;
            const double low_sum = row_product(low);
            row_sum[j] = keep_half<first, group_lanes>(low_sum, row_product(low + first), group);
          } else {
            row_sum[j] = row_product(j);
          }
        }
        if constexpr (group_lanes > 1) scatter_halves<live, first / 2, group_lanes>(row_sum, group);
        double* direct = partial + (I * A.blocks + J) * Edge;
        double* transpose = partial + (J * A.blocks + I) * Edge;
        COSIM_FEM_UNROLL
        for (unsigned m = 0; m < per_lane; ++m) {
          direct[group.rank + m * group_lanes] = row_sum[m];
          if (I != J) transpose[group.rank + m * group_lanes] = transposed[m];
        }
      });
}

}  // namespace

void check_symmetric_tile_edge(std::size_t edge) {
  for (unsigned e : symmetric_tile_edges)
    if (e == edge) return;
  throw InputError("solver = \"dense\": tile edge " + std::to_string(edge) +
                   " is not one of 16, 32, 64");
}

std::size_t symmetric_tile_values(std::size_t n, std::size_t edge) {
  const std::size_t blocks = blocks_of(n, edge);
  return blocks * (blocks + 1) / 2 * edge * edge;
}

std::size_t symmetric_tile_partials(std::size_t n, std::size_t edge) {
  const std::size_t blocks = blocks_of(n, edge);
  return blocks * blocks * edge;
}

std::vector<double> pack_symmetric_tiles(std::span<const double> dense, std::size_t n,
                                         std::size_t row_stride, std::size_t edge) {
  check_symmetric_tile_edge(edge);
  if (n > 0 && dense.size() < (n - 1) * row_stride + n)
    throw InternalError("pack_symmetric_tiles: fewer values than n rows");
  SymmetricTiles A{n, edge, blocks_of(n, edge), nullptr};
  std::vector<double> tiles(symmetric_tile_values(n, edge), 0.0);
  for (std::size_t I = 0; I < A.blocks; ++I)
    for (std::size_t J = I; J < A.blocks; ++J) {
      double* tile = tiles.data() + A.tile_index(I, J) * edge * edge;
      for (std::size_t r = 0; r < edge && I * edge + r < n; ++r)
        for (std::size_t c = 0; c < edge && J * edge + c < n; ++c)
          tile[r * edge + c] = dense[(I * edge + r) * row_stride + J * edge + c];
    }
  return tiles;
}

void symmetric_tile_products(const Backend& backend, const SymmetricTiles& A, const double* b,
                             double* partial, const FusedRows& fused) {
  if (A.n == 0) return;
  switch (A.edge) {
    case 16:
      return tile_products<16>(backend, A, b, partial, fused);
    case 32:
      return tile_products<32>(backend, A, b, partial, fused);
    case 64:
      return tile_products<64>(backend, A, b, partial, fused);
    default:
      check_symmetric_tile_edge(A.edge);
  }
}

void symmetric_tile_sums(const Backend& backend, const SymmetricTiles& A, const double* partial,
                         double* x, const RowCorrection& correction) {
  const std::size_t n = A.n, edge = A.edge, blocks = A.blocks;
  const RowCorrection z = correction;
  // Row i by a group of sum_lanes lanes (GPU), each over every sum_lanes-th column block and
  // correction row, then a butterfly sum: n x 8 threads rather than n, each with 1/8 of the
  // ~blocks + k dependent loads.
  constexpr unsigned sum_lanes = 8;
  forall_lanes(backend, n, sum_lanes, [=] COSIM_LAMBDA(std::size_t i, Lanes group) {
    const std::size_t I = i / edge, r = i % edge;
    double y = 0;
    for (std::size_t J = group.rank; J < blocks; J += group.size)
      y += partial[(I * blocks + J) * edge + r];
    if (z.count != nullptr) {
      const std::size_t k = std::size_t(z.count[0]);
      for (std::size_t a = group.rank; a < k; a += group.size) y -= z.rows[a * n + i] * z.weight[a];
    }
    y = group.sum(y);
    if (group.leader()) x[i] = y;
  });
}

}  // namespace cosim::fem
