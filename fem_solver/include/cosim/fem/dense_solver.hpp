// The dense direct solver of the implicit steps on small meshes: the inverse of the
// window-independent system S0, computed once on the host and held on the backend, and a
// per-window low-rank correction S = S0 + P U P^T (the contact rows, Woodbury) applied in the same
// dense mat-vec. One source for CPU and CUDA (forall, Team); docs/fem.md gives the algebra.
#pragma once

#include <cstdint>
#include <span>

#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"

namespace cosim::fem {

namespace dense_detail {
struct Operator;
}

class DenseSolver {
 public:
  // S0: the n x n symmetric positive definite CSR matrix (host memory). max_update_rows: the most
  // rows P a later update may touch (k_max). Refuses (InputError naming the limit and the memory
  // asked) when memory_bytes(n, k_max) exceeds memory_limit [bytes]. chunks: the pieces of the
  // mat-vec's columns summed apart (0: automatic, per backend).
  DenseSolver(const Backend& backend, std::span<const std::int32_t> row_start,
              std::span<const std::int32_t> column, std::span<const double> values,
              std::size_t max_update_rows, std::size_t memory_limit, unsigned chunks = 0);

  // The bytes of the dense operator on the backend: n rows of n + k_max doubles.
  static std::size_t memory_bytes(std::size_t n, std::size_t max_update_rows);

  // A new correction S = S0 + P U P^T, in two calls. begin_update: the k rows P (host, distinct,
  // k <= k_max), uploaded in one copy; returns them on the backend, for the caller to build U.
  // finish_update: U, the symmetric k x k matrix on the backend (row-major); builds I + U C
  // (C = S0^-1[P, P]), solves it by Gauss-Jordan with partial pivoting in one team, and folds the
  // result into the k extra rows of the operator. Waits for the backend once (NumericalError if
  // I + U C is singular; the solver then applies no correction).
  const std::uint32_t* begin_update(std::span<const std::uint32_t> rows);
  void finish_update(const double* low_rank);

  // x = S^-1 b on the backend (n values each, device pointers; x must not alias b).
  // Asynchronous on CUDA and free of host work, so it can be captured into a CUDA graph.
  void solve(const double* b, double* x) const;

  std::size_t rows() const noexcept { return n_; }
  std::size_t update_rows() const noexcept { return k_; }
  double setup_seconds() const noexcept { return setup_seconds_; }  // the host inverse [s]

 private:
  dense_detail::Operator view() const;
  Backend backend_;
  std::size_t n_, k_max_, stride_, chunks_, k_ = 0;
  double setup_seconds_ = 0;
  // Row j: S0^-1[j, 0 .. n), then W[0 .. k_max)[j] with W = (I + U C)^-1 U S0^-1[P, :].
  DeviceArray<double> operator_;
  DeviceArray<double> partial_;  // chunks x (n + k_max) partial sums of one solve
  DeviceArray<double> weight_;   // k_max: w = W b
  // [k, P_0 .. P_(k-1), unused]: k is read by the kernels, so a captured solve stays valid.
  DeviceArray<std::uint32_t> row_;
  // Gauss-Jordan: [I + U C | U] (k x 2k), pivot search and elimination scratch, status.
  DeviceArray<double> augmented_, pivot_scratch_, status_;
};

}  // namespace cosim::fem
