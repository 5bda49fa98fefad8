// Eigen SimplicialLDLT behind a small interface, so Eigen stays out of the nvcc-compiled sources.
#include "cosim/fem/direct_solver.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <vector>

#include "cosim/core/errors.hpp"

namespace cosim::fem {

struct DirectSolver::Impl {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  bool analysed = false;
};

DirectSolver::DirectSolver() : impl_(std::make_unique<Impl>()) {}
DirectSolver::~DirectSolver() = default;

void DirectSolver::factor(std::span<const std::int32_t> row_start,
                          std::span<const std::int32_t> column, std::span<const double> values) {
  const Eigen::Index n = Eigen::Index(row_start.size() - 1);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(values.size());
  for (Eigen::Index i = 0; i < n; ++i)
    for (std::int32_t k = row_start[i]; k < row_start[i + 1]; ++k)
      entries.emplace_back(i, column[k], values[k]);
  Eigen::SparseMatrix<double> matrix(n, n);
  matrix.setFromTriplets(entries.begin(), entries.end());
  // Explicit zeros are kept, so the pattern (and its analysis) is the same every time.
  if (!impl_->analysed) {
    impl_->ldlt.analyzePattern(matrix);
    impl_->analysed = true;
  }
  impl_->ldlt.factorize(matrix);
  if (impl_->ldlt.info() != Eigen::Success)
    throw NumericalError(
        "sparse Cholesky (SimplicialLDLT) of the implicit system failed: the "
        "matrix is not positive definite");
}

void DirectSolver::solve(std::span<const double> b, std::span<double> x) const {
  Eigen::Map<const Eigen::VectorXd> rhs(b.data(), Eigen::Index(b.size()));
  Eigen::Map<Eigen::VectorXd> solution(x.data(), Eigen::Index(x.size()));
  solution = impl_->ldlt.solve(rhs);
}

}  // namespace cosim::fem
