// A symmetric n x n matrix held as its upper-triangular square tiles (edge x edge doubles each,
// contiguous, tile (I, J) for I <= J in row-major order), about half the bytes of the full
// matrix, and its mat-vec: each tile gives A_IJ b_J to row block I and A_IJ^T b_I to row block J.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cosim/core/backend.hpp"
#include "cosim/core/host_device.hpp"

namespace cosim::fem {

// The tile edges the mat-vec is compiled for (a warp of 32 lanes holds the columns of one tile of
// 32 or 64, or of two tiles of 16).
inline constexpr unsigned symmetric_tile_edges[] = {16, 32, 64};
// 64: a CN step on the H100 at 2,716 rows took 24.9 us, against 27.0 (32) and 40.7 (16).
inline constexpr unsigned default_symmetric_tile_edge = 64;

struct SymmetricTiles {
  std::size_t n = 0, edge = 0, blocks = 0;  // blocks = ceil(n / edge) row (and column) blocks
  const double* values = nullptr;           // tile_count() tiles of edge^2 values

  COSIM_HD std::size_t tile_count() const { return blocks * (blocks + 1) / 2; }
  // The place of tile (I, J), I <= J: the rows above I hold blocks - i tiles each.
  COSIM_HD std::size_t tile_index(std::size_t I, std::size_t J) const {
    return I * blocks - I * (I - 1) / 2 + (J - I);  // I = 0: 0 * (0 - 1) is 0
  }
  // A[i][j] for i, j < n.
  COSIM_HD double entry(std::size_t i, std::size_t j) const {
    std::size_t I = i / edge, J = j / edge, r = i % edge, c = j % edge;
    if (I > J) {
      const std::size_t swap_block = I, swap_place = r;
      I = J, r = c, J = swap_block, c = swap_place;
    }
    return values[tile_index(I, J) * edge * edge + r * edge + c];
  }
};

// InputError unless edge is one of symmetric_tile_edges.
void check_symmetric_tile_edge(std::size_t edge);

// The doubles the tiles of an n x n matrix take (tile_count() edge^2), and those of the partial
// sums of one mat-vec (blocks x blocks x edge: one slot of edge values per (row block, tile)).
std::size_t symmetric_tile_values(std::size_t n, std::size_t edge);
std::size_t symmetric_tile_partials(std::size_t n, std::size_t edge);

// The tiles of the symmetric n x n matrix `dense` (host, row i at dense[i * row_stride]), padded
// with zeros beyond n. Throws InputError when edge is not one of symmetric_tile_edges.
std::vector<double> pack_symmetric_tiles(std::span<const double> dense, std::size_t n,
                                         std::size_t row_stride, std::size_t edge);

// Dot products fused into the mat-vec's launch: out[a] = sum_j rows[a * n + j] b[j] for
// a < count[0] (read on the device, so a captured launch follows it), at most max_rows.
struct FusedRows {
  const double* rows = nullptr;
  const std::uint32_t* count = nullptr;
  std::size_t max_rows = 0;
  double* out = nullptr;
};

// A correction subtracted from the mat-vec's rows: x[i] = y[i] - sum_a rows[a * n + i] weight[a],
// for a < count[0] (none when count is null).
struct RowCorrection {
  const double* rows = nullptr;
  const double* weight = nullptr;
  const std::uint32_t* count = nullptr;
};

// Launch 1 of y = A b: partial[(I * blocks + J) * edge + r] = (A_IJ b_J)[r] for every row block I
// and column block J (A_IJ = A_JI^T below the diagonal), each tile read once; plus `fused`.
// Asynchronous on CUDA; b and partial on the backend.
void symmetric_tile_products(const Backend& backend, const SymmetricTiles& A, const double* b,
                             double* partial, const FusedRows& fused = {});

// Launch 2: x[i] = sum_J partial[(I * blocks + J) * edge + r] (J in order: deterministic), minus
// `correction`, for i = I * edge + r < n.
void symmetric_tile_sums(const Backend& backend, const SymmetricTiles& A, const double* partial,
                         double* x, const RowCorrection& correction = {});

}  // namespace cosim::fem
