// The CPU direct solver for the implicit steps: Eigen's sparse Cholesky (SimplicialLDLT) of a
// symmetric positive definite CSR matrix, factored once per change of the matrix.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

namespace cosim::fem {

class DirectSolver {
 public:
  DirectSolver();
  ~DirectSolver();
  // Factors the n x n CSR matrix (host memory). Throws cosim::NumericalError when it is not
  // positive definite.
  void factor(std::span<const std::int32_t> row_start, std::span<const std::int32_t> column,
              std::span<const double> values);
  // x = A^-1 b (host memory, n values each).
  void solve(std::span<const double> b, std::span<double> x) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cosim::fem
