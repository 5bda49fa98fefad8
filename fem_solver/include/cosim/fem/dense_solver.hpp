// The dense direct solver of the implicit steps on small meshes: the inverse of the
// window-independent system S0, computed once on the host and held on the backend, and a
// per-window low-rank correction S = S0 + P U P^T (the contact rows, Woodbury) applied in the same
// launches. S0^-1 is held as upper-triangular tiles (symmetric_tiles.hpp: half the bytes, ~31 MB
// for the paper's tool, inside the H100's L2). One source for CPU and CUDA (forall, forall_lanes,
// Team); docs/fem.md gives the algebra.
#pragma once

#include <cstdint>
#include <span>

#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/fem/symmetric_tiles.hpp"

namespace cosim::fem {

namespace dense_detail {
struct Operator;
}

class DenseSolver {
 public:
  // S0: the n x n symmetric positive definite CSR matrix (host memory). max_update_rows: the most
  // rows P a later update may touch (k_max). Refuses (InputError naming the limit and the memory
  // asked) when memory_bytes(n, k_max, tile_edge) exceeds memory_limit [bytes]. tile_edge: the
  // edge of the inverse's tiles, 16, 32 or 64 (0: default_symmetric_tile_edge); InputError else.
  DenseSolver(const Backend& backend, std::span<const std::int32_t> row_start,
              std::span<const std::int32_t> column, std::span<const double> values,
              std::size_t max_update_rows, std::size_t memory_limit, unsigned tile_edge = 0);

  // The bytes the solver holds on the backend: the tiles of S0^-1, the k_max rows of W and of Z
  // (n doubles each), the partial sums of one mat-vec (blocks^2 tile_edge doubles) and w.
  static std::size_t memory_bytes(std::size_t n, std::size_t max_update_rows,
                                  unsigned tile_edge = default_symmetric_tile_edge);

  // A new correction S = S0 + P U P^T, in two calls. begin_update: the k rows P (host, distinct,
  // k <= k_max), uploaded in one copy; returns them on the backend, for the caller to build U.
  // finish_update: U, the symmetric k x k matrix on the backend (row-major); builds I + U C
  // (C = S0^-1[P, P]), solves it by Gauss-Jordan with partial pivoting in one team, and folds the
  // result into the k rows of W = (I + U C)^-1 U Z^T (Z = S0^-1[:, P], also kept). Waits for the
  // backend once (NumericalError if I + U C is singular; the solver then applies no correction).
  const std::uint32_t* begin_update(std::span<const std::uint32_t> rows);
  void finish_update(const double* low_rank);

  // x = S^-1 b on the backend (n values each, device pointers; x must not alias b).
  // Asynchronous on CUDA and free of host work, so it can be captured into a CUDA graph. Two
  // launches: the tile products with w = W b fused, then y - Z w row by row.
  void solve(const double* b, double* x) const;

  // CUDA only (false elsewhere, or where the device has no persisting L2): sets aside persisting
  // L2 for the tiles of S0^-1 (cudaLimitPersistingL2CacheSize, up to the device's maximum) and an
  // access-policy window over them on the backend's stream (hit ratio = the share that fits), so
  // that other traffic does not evict them between steps. Undone by the destructor. Returns
  // whether the window is set; l2_window_bytes() gives its size [bytes].
  bool persist_in_l2();
  std::size_t l2_window_bytes() const noexcept { return l2_window_bytes_; }
  // The same window on every kernel node of a captured graph (a cudaGraph_t, before
  // instantiation), which does not take it from the stream in every CUDA version. No-op without.
  void apply_l2_window(void* graph) const;
  ~DenseSolver();
  DenseSolver(const DenseSolver&) = delete;
  DenseSolver& operator=(const DenseSolver&) = delete;

  std::size_t rows() const noexcept { return n_; }
  std::size_t update_rows() const noexcept { return k_; }
  double setup_seconds() const noexcept { return setup_seconds_; }  // the host inverse [s]

 private:
  dense_detail::Operator view() const;
  SymmetricTiles tiles() const;
  Backend backend_;
  std::size_t n_, k_max_, edge_, k_ = 0;
  double setup_seconds_ = 0;
  std::size_t l2_window_bytes_ = 0;
  double l2_hit_ratio_ = 0;
  DeviceArray<double> tiles_;       // S0^-1 as upper-triangular tiles
  DeviceArray<double> correction_;  // Z^T then W: 2 x k_max rows of n (row a of Z^T: S0^-1[P_a, :])
  DeviceArray<double> partial_;     // blocks x blocks x edge partial sums of one solve
  DeviceArray<double> weight_;      // k_max: w = W b
  // [k, P_0 .. P_(k-1), unused]: k is read by the kernels, so a captured solve stays valid.
  DeviceArray<std::uint32_t> row_;
  // Gauss-Jordan: [I + U C | U] (k x 2k), pivot search and elimination scratch, status.
  DeviceArray<double> augmented_, pivot_scratch_, status_;
};

}  // namespace cosim::fem
