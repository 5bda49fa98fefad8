// Jacobi-preconditioned conjugate gradients for a CSR matrix, one source for CPU and CUDA.
// All scalars stay in device memory (dot products by a fixed-order chunked reduction, so CPU
// and GPU sum in the same order), the host looks at the residual only every `check_every`
// iterations, and on CUDA those iterations are captured once into a CUDA graph and replayed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"

namespace cosim::fem {

namespace pcg_detail {
struct View;
}

struct PcgResult {
  int iterations = 0;
  double relative_residual = 0;  // ||b - A x|| / ||b||
};

class PcgSolver {
 public:
  // row_start/column: the CSR pattern in the backend's memory (n rows); kept by pointer.
  PcgSolver(const Backend& backend, const std::int32_t* row_start, const std::int32_t* column,
            std::size_t n, int check_every = 8, bool use_cuda_graphs = true);
  ~PcgSolver();
  PcgSolver(const PcgSolver&) = delete;
  PcgSolver& operator=(const PcgSolver&) = delete;

  // Solves A x = b to ||r|| <= tolerance ||b||, with x the initial guess on entry. `values`
  // (CSR values of A, symmetric positive definite) and `inverse_diagonal` live on the backend.
  // Throws cosim::NumericalError when max_iterations pass without convergence.
  PcgResult solve(const double* values, const double* inverse_diagonal, const double* b, double* x,
                  double tolerance, int max_iterations);

 private:
  using View = pcg_detail::View;
  View view();

  Backend backend_;
  const std::int32_t* row_start_;
  const std::int32_t* column_;
  std::size_t n_;
  int check_every_;
  bool use_graphs_;
  DeviceArray<double> r_, z_, p_, q_;
  // Pairs of partial sums, all reduction levels one after another; two buffers, so a kernel
  // can finish one reduction while it starts the next.
  DeviceArray<double> partials_a_, partials_b_;
  std::vector<std::size_t> level_offset_, level_size_;  // in pairs
  DeviceArray<double> scalars_;
  struct Graph;
  std::unique_ptr<Graph> graph_;
};

}  // namespace cosim::fem
