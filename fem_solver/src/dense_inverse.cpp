// Dense inverse of the implicit system for the dense solver: one sparse Cholesky, then blocks of
// the identity's columns solved on the OpenMP threads (Eigen stays out of the nvcc sources).
#include "cosim/fem/dense_inverse.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace cosim::fem {

std::vector<double> dense_inverse(std::span<const std::int32_t> row_start,
                                  std::span<const std::int32_t> column,
                                  std::span<const double> values, std::size_t row_stride) {
  const std::size_t n = row_start.size() - 1;
  if (row_stride < n) throw InternalError("dense_inverse: row stride below the row count");
  const auto start = WallClock::now();
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(values.size());
  for (std::size_t i = 0; i < n; ++i)
    for (std::int32_t k = row_start[i]; k < row_start[i + 1]; ++k)
      entries.emplace_back(Eigen::Index(i), column[k], values[k]);
  const auto size = Eigen::Index(n);
  Eigen::SparseMatrix<double> matrix(size, size);
  matrix.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(matrix);
  if (ldlt.info() != Eigen::Success || (ldlt.vectorD().array() <= 0).any())
    throw NumericalError(
        "sparse Cholesky (SimplicialLDLT) for the dense inverse failed: the implicit system is "
        "not positive definite");
  std::vector<double> inverse(n * row_stride, 0.0);
  // Column j of A^-1 goes to row j (A^-1 is symmetric); each thread writes its own rows.
  constexpr std::size_t block = 64;
  const std::size_t blocks = (n + block - 1) / block;
#pragma omp parallel for schedule(dynamic)
  for (std::ptrdiff_t b = 0; b < std::ptrdiff_t(blocks); ++b) {
    const std::size_t first = std::size_t(b) * block, width = std::min(block, n - first);
    Eigen::MatrixXd identity = Eigen::MatrixXd::Zero(size, Eigen::Index(width));
    for (std::size_t c = 0; c < width; ++c) identity(Eigen::Index(first + c), Eigen::Index(c)) = 1;
    const Eigen::MatrixXd columns = ldlt.solve(identity);
    for (std::size_t c = 0; c < width; ++c)
      for (std::size_t i = 0; i < n; ++i)
        inverse[(first + c) * row_stride + i] = columns(Eigen::Index(i), Eigen::Index(c));
  }
  // Symmetrise: entry (i, j), i < j, and (j, i) are written by the thread of row i only.
#pragma omp parallel for schedule(dynamic, 16)
  for (std::ptrdiff_t r = 0; r < std::ptrdiff_t(n); ++r) {
    const std::size_t i = std::size_t(r);
    for (std::size_t j = i + 1; j < n; ++j) {
      const double mean = 0.5 * (inverse[i * row_stride + j] + inverse[j * row_stride + i]);
      inverse[i * row_stride + j] = mean;
      inverse[j * row_stride + i] = mean;
    }
  }
  int threads = 1;
#if defined(_OPENMP)
  threads = omp_get_max_threads();
#endif
  spdlog::info("dense solver: inverse of the {}-row system in {} on {} host threads",
               count_text(double(n)), with_unit(seconds_since(start), "s"), threads);
  return inverse;
}

}  // namespace cosim::fem
