// The inverse of a sparse symmetric positive definite matrix as a dense matrix, on the host:
// Eigen's sparse Cholesky (SimplicialLDLT) once, then the identity's columns solved in parallel.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace cosim::fem {

// A^-1 of the n x n CSR matrix A (host memory), row i at out[i * row_stride + j] for j < n, the
// rest of each row (row_stride - n values) zero. Symmetrised, (X + X^T) / 2, so that rows and
// columns read alike. Throws cosim::NumericalError when A is not positive definite.
std::vector<double> dense_inverse(std::span<const std::int32_t> row_start,
                                  std::span<const std::int32_t> column,
                                  std::span<const double> values, std::size_t row_stride);

}  // namespace cosim::fem
