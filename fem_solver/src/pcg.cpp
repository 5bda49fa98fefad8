// Preconditioned CG with device-resident scalars and a fixed-order reduction (see pcg.hpp).
#include "cosim/fem/pcg.hpp"

#include <cmath>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"

#if defined(__CUDACC__)
#include <cuda_runtime.h>

#include "cosim/core/cuda_check.hpp"
#endif

namespace cosim::fem {

namespace pcg_detail {
// Elements (or pairs of partials) summed by one thread; the last level is summed by one thread.
constexpr std::size_t chunk = 16;
constexpr std::size_t last_level_max = 512;

// Scalars kept on the device.
enum Scalar : int {
  rz,            // r . z of the current iterate
  pq,            // p . A p
  alpha,
  beta,
  rr,            // r . r
  bb,            // b . b
  threshold,     // tolerance^2 b . b
  converged,     // 1 once r . r <= threshold
  iterations,    // iterations that changed x
  scalar_count
};

// What the kernels read: raw pointers and sizes (nvcc's extended lambdas may not live in private
// member functions, so the kernels are free functions over this view).
struct View {
  Backend backend;
  const std::int32_t* row_start;
  const std::int32_t* column;
  std::size_t n;
  double *r, *z, *p, *q, *partials, *scalars;
  const std::size_t* level_offset;
  const std::size_t* level_size;
  std::size_t levels;
};

void reduce_levels(const View& v);
void initialise(const View& v, const double* values, const double* inverse_diagonal,
                const double* b, double* x, double tolerance);
void iterate(const View& v, const double* values, const double* inverse_diagonal, double* x);
}  // namespace pcg_detail

using namespace pcg_detail;

struct PcgSolver::Graph {
#if defined(__CUDACC__)
  cudaGraphExec_t exec = nullptr;
  const double* values = nullptr;
  const double* inverse_diagonal = nullptr;
  double* x = nullptr;
  ~Graph() {
    if (exec) cudaGraphExecDestroy(exec);
  }
#endif
};

PcgSolver::PcgSolver(const Backend& backend, const std::int32_t* row_start,
                     const std::int32_t* column, std::size_t n, int check_every,
                     bool use_cuda_graphs)
    : backend_(backend),
      row_start_(row_start),
      column_(column),
      n_(n),
      check_every_(check_every),
      use_graphs_(use_cuda_graphs),
      r_(backend, n),
      z_(backend, n),
      p_(backend, n),
      q_(backend, n),
      scalars_(backend, scalar_count),
      graph_(std::make_unique<Graph>()) {
  std::size_t size = (n + chunk - 1) / chunk, offset = 0;
  level_offset_.push_back(offset);
  level_size_.push_back(size);
  while (size > last_level_max) {
    offset += size;
    size = (size + chunk - 1) / chunk;
    level_offset_.push_back(offset);
    level_size_.push_back(size);
  }
  partials_ = DeviceArray<double>(backend, 2 * (offset + size));
}

PcgSolver::~PcgSolver() = default;

PcgSolver::View PcgSolver::view() {
  return {backend_,        row_start_,           column_,    n_,
          r_.data(),       z_.data(),            p_.data(),  q_.data(),
          partials_.data(), scalars_.data(),     level_offset_.data(), level_size_.data(),
          level_offset_.size()};
}

// Sums the pairs of level 0 down to the last level (which the scalar kernels finish).
void pcg_detail::reduce_levels(const View& v) {
  for (std::size_t level = 1; level < v.levels; ++level) {
    const double* in = v.partials + 2 * v.level_offset[level - 1];
    double* out = v.partials + 2 * v.level_offset[level];
    const std::size_t in_size = v.level_size[level - 1];
    forall(v.backend, v.level_size[level], [=] COSIM_LAMBDA(std::size_t c) {
      double s0 = 0, s1 = 0;
      const std::size_t end = (c + 1) * chunk < in_size ? (c + 1) * chunk : in_size;
      for (std::size_t k = c * chunk; k < end; ++k) {
        s0 += in[2 * k];
        s1 += in[2 * k + 1];
      }
      out[2 * c] = s0;
      out[2 * c + 1] = s1;
    });
  }
}

void pcg_detail::initialise(const View& v, const double* values, const double* inverse_diagonal,
                            const double* b, double* x, double tolerance) {
  const std::int32_t *row_start = v.row_start, *column = v.column;
  double *r = v.r, *z = v.z, *p = v.p, *partials = v.partials, *s = v.scalars;
  const std::size_t n = v.n;
  const double* last = partials + 2 * v.level_offset[v.levels - 1];
  const std::size_t last_size = v.level_size[v.levels - 1];
  // r = b - A x, z = D^-1 r, p = z; partial sums of r.r and b.b.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double s0 = 0, s1 = 0;
    const std::size_t end = (c + 1) * chunk < n ? (c + 1) * chunk : n;
    for (std::size_t i = c * chunk; i < end; ++i) {
      double ax = 0;
      for (std::int32_t k = row_start[i]; k < row_start[i + 1]; ++k) ax += values[k] * x[column[k]];
      r[i] = b[i] - ax;
      z[i] = inverse_diagonal[i] * r[i];
      p[i] = z[i];
      s0 += r[i] * r[i];
      s1 += b[i] * b[i];
    }
    partials[2 * c] = s0;
    partials[2 * c + 1] = s1;
  });
  reduce_levels(v);
  forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
    double s0 = 0, s1 = 0;
    for (std::size_t k = 0; k < last_size; ++k) {
      s0 += last[2 * k];
      s1 += last[2 * k + 1];
    }
    s[rr] = s0;
    s[bb] = s1;
    s[threshold] = tolerance * tolerance * s1;
    s[converged] = s0 <= s[threshold] ? 1 : 0;
    s[iterations] = 0;
  });
  // r . z
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double s0 = 0;
    const std::size_t end = (c + 1) * chunk < n ? (c + 1) * chunk : n;
    for (std::size_t i = c * chunk; i < end; ++i) s0 += r[i] * z[i];
    partials[2 * c] = s0;
    partials[2 * c + 1] = 0;
  });
  reduce_levels(v);
  forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
    double s0 = 0;
    for (std::size_t k = 0; k < last_size; ++k) s0 += last[2 * k];
    s[rz] = s0;
  });
}

void pcg_detail::iterate(const View& v, const double* values, const double* inverse_diagonal,
                         double* x) {
  const std::int32_t *row_start = v.row_start, *column = v.column;
  double *r = v.r, *z = v.z, *p = v.p, *q = v.q, *partials = v.partials, *s = v.scalars;
  const std::size_t n = v.n;
  const double* last = partials + 2 * v.level_offset[v.levels - 1];
  const std::size_t last_size = v.level_size[v.levels - 1];
  // q = A p and p . q.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double s0 = 0;
    const std::size_t end = (c + 1) * chunk < n ? (c + 1) * chunk : n;
    for (std::size_t i = c * chunk; i < end; ++i) {
      double ap = 0;
      for (std::int32_t k = row_start[i]; k < row_start[i + 1]; ++k) ap += values[k] * p[column[k]];
      q[i] = ap;
      s0 += p[i] * ap;
    }
    partials[2 * c] = s0;
    partials[2 * c + 1] = 0;
  });
  reduce_levels(v);
  forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
    double s0 = 0;
    for (std::size_t k = 0; k < last_size; ++k) s0 += last[2 * k];
    s[pq] = s0;
    // A converged (or broken-down) solve is frozen: the iterations left in the batch change nothing.
    s[alpha] = (s[converged] != 0 || !(s0 > 0)) ? 0.0 : s[rz] / s0;
  });
  // x += alpha p, r -= alpha q, z = D^-1 r; r . z and r . r.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    const double a = s[alpha];
    double s0 = 0, s1 = 0;
    const std::size_t end = (c + 1) * chunk < n ? (c + 1) * chunk : n;
    for (std::size_t i = c * chunk; i < end; ++i) {
      x[i] += a * p[i];
      r[i] -= a * q[i];
      z[i] = inverse_diagonal[i] * r[i];
      s0 += r[i] * z[i];
      s1 += r[i] * r[i];
    }
    partials[2 * c] = s0;
    partials[2 * c + 1] = s1;
  });
  reduce_levels(v);
  forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
    double s0 = 0, s1 = 0;
    for (std::size_t k = 0; k < last_size; ++k) {
      s0 += last[2 * k];
      s1 += last[2 * k + 1];
    }
    if (s[converged] != 0 || s[alpha] == 0.0) {
      s[beta] = 0;
      s[converged] = 1;
      return;
    }
    s[iterations] += 1;
    s[rr] = s1;
    s[beta] = s0 / s[rz];
    s[rz] = s0;
    if (s1 <= s[threshold]) s[converged] = 1;
  });
  forall(v.backend, n, [=] COSIM_LAMBDA(std::size_t i) { p[i] = z[i] + s[beta] * p[i]; });
}

PcgResult PcgSolver::solve(const double* values, const double* inverse_diagonal, const double* b,
                           double* x, double tolerance, int max_iterations) {
  const View v = view();
  initialise(v, values, inverse_diagonal, b, x, tolerance);
  double host[scalar_count];
  for (int done = 0;;) {
    bool launched = false;
#if defined(__CUDACC__)
    if (backend_.is_cuda() && use_graphs_) {
      auto stream = static_cast<cudaStream_t>(backend_.stream());
      Graph& g = *graph_;
      if (!g.exec || g.values != values || g.inverse_diagonal != inverse_diagonal || g.x != x) {
        if (g.exec) COSIM_CUDA_CHECK(cudaGraphExecDestroy(g.exec));
        g.exec = nullptr;
        cudaGraph_t graph = nullptr;
        COSIM_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
        for (int k = 0; k < check_every_; ++k) iterate(v, values, inverse_diagonal, x);
        COSIM_CUDA_CHECK(cudaStreamEndCapture(stream, &graph));
        COSIM_CUDA_CHECK(cudaGraphInstantiate(&g.exec, graph, 0));
        COSIM_CUDA_CHECK(cudaGraphDestroy(graph));
        g.values = values;
        g.inverse_diagonal = inverse_diagonal;
        g.x = x;
      }
      COSIM_CUDA_CHECK(cudaGraphLaunch(g.exec, stream));
      launched = true;
    }
#endif
    if (!launched)
      for (int k = 0; k < check_every_; ++k) iterate(v, values, inverse_diagonal, x);
    done += check_every_;
    scalars_.copy_to_host(std::span<double>(host, scalar_count));
    if (host[converged] != 0 || done >= max_iterations) {
      const double relative =
          host[bb] > 0 ? std::sqrt(host[rr] / host[bb]) : std::sqrt(host[rr]);
      if (host[converged] == 0 || !(host[rr] <= host[threshold]))
        throw NumericalError("conjugate gradients did not converge: relative residual " +
                             std::to_string(relative) + " after " +
                             std::to_string(int(host[iterations])) + " iterations (tolerance " +
                             std::to_string(tolerance) + ", limit " +
                             std::to_string(max_iterations) + ")");
      return {int(host[iterations]), relative};
    }
  }
}

}  // namespace cosim::fem
