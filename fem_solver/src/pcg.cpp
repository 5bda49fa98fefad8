// Preconditioned CG with device-resident scalars and a fixed-order reduction (see pcg.hpp).
//
// One iteration is three launches (plus one per extra reduction level on large meshes):
//   1. q = A p, partial sums of p . q                                  -> partials_a
//   2. every thread finishes p . q itself (same order everywhere), alpha = r.z / p.q;
//      x += alpha p, r -= alpha q, z = D^-1 r, partial sums of r.z, r.r -> partials_b
//   3. every thread finishes r.z, r.r itself, beta = r.z_new / r.z; p = z + beta p
// Because kernel 3 reads r.z and the convergence flag of the iteration before while thread 0
// writes this iteration's, those two live in two slots used alternately (parity of the
// iteration within a batch; batches have an even length, so each batch starts on slot 0).
// On the CPU the totals of 2 and 3 are finished first by a one-thread loop instead (a launch
// is cheap there, a redundant sum per chunk is not); the order of summation is the same.
#include "cosim/fem/pcg.hpp"

#include <cmath>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/units.hpp"

#if defined(__CUDACC__)
#include <cuda_runtime.h>

#include "cosim/core/cuda_check.hpp"
#endif

namespace cosim::fem {

namespace pcg_detail {
// Elements (or pairs of partials) summed by one thread; the last level is summed by each thread
// of the kernel that needs the total, so it must stay short: with 512 pairs there, every one of
// the ~170 threads of the 2,716-node tool read 2 x 170 partials serially, and one CG iteration
// cost 86 us on the H100 (measured); with at most 16 it is one more (cheap) level kernel.
constexpr std::size_t chunk = 16;
constexpr std::size_t last_level_max = 16;
// Rows per thread in the vector kernels (level 0 of the sums). One: with 16 rows a thread the
// SpMV was a serial chain of dependent loads, and a CG iteration cost ~80 us on the H100 at any
// mesh size (latency, not bandwidth).
constexpr std::size_t rows_per_thread = 1;

// Scalars kept on the device.
enum Scalar : int {
  rz_slot = 0,         // r . z of the current iterate, slots 0 and 1
  converged_slot = 2,  // 1 once r . r <= threshold (or frozen), slots 2 and 3
  pq = 4,              // p . A p (for inspection)
  alpha,
  beta,
  rr,          // r . r
  bb,          // b . b
  threshold,   // tolerance^2 b . b
  iterations,  // iterations that changed x
  rz_total,    // r . z and r . r of this iteration, when one thread finishes the sums (CPU)
  rr_total,
  scalar_count
};

// What the kernels read: raw pointers and sizes (nvcc's extended lambdas may not live in private
// member functions, so the kernels are free functions over this view).
struct View {
  Backend backend;
  const std::int32_t* row_start;
  const std::int32_t* column;
  std::size_t n;
  double *r, *z, *p, *q, *partials_a, *partials_b, *scalars;
  const std::size_t* level_offset;
  const std::size_t* level_size;
  std::size_t levels;
  // GPU: every thread of a kernel finishes the sums it needs (no extra launch); CPU: one
  // single-thread loop does it first (redundant sums would cost the CPU, launches do not).
  bool each_thread_finishes;
  const double* last_level(const double* partials) const {
    return partials + 2 * level_offset[levels - 1];
  }
  std::size_t last_size() const { return level_size[levels - 1]; }
};

void reduce_levels(const View& v, double* partials);
void initialise(const View& v, const double* values, const double* inverse_diagonal,
                const double* b, double* x, double tolerance);
void iterate(const View& v, const double* values, const double* inverse_diagonal, double* x,
             int parity);

// Sums `size` pairs in order.
COSIM_HD inline void sum_pairs(const double* pairs, std::size_t size, double& first,
                               double& second) {
  first = 0;
  second = 0;
  for (std::size_t k = 0; k < size; ++k) {
    first += pairs[2 * k];
    second += pairs[2 * k + 1];
  }
}

// The rows of thread c, within n.
COSIM_HD inline std::size_t rows_end(std::size_t c, std::size_t n) {
  return (c + 1) * rows_per_thread < n ? (c + 1) * rows_per_thread : n;
}

// The end of a chunk of `chunk` items starting at c * chunk, within n.
COSIM_HD inline std::size_t chunk_end(std::size_t c, std::size_t n) {
  return (c + 1) * chunk < n ? (c + 1) * chunk : n;
}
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
  std::size_t size = (n + rows_per_thread - 1) / rows_per_thread, offset = 0;
  level_offset_.push_back(offset);
  level_size_.push_back(size);
  while (size > last_level_max) {
    offset += size;
    size = (size + chunk - 1) / chunk;
    level_offset_.push_back(offset);
    level_size_.push_back(size);
  }
  partials_a_ = DeviceArray<double>(backend, 2 * (offset + size));
  partials_b_ = DeviceArray<double>(backend, 2 * (offset + size));
  if (check_every_ % 2 != 0) ++check_every_;  // batches of even length (see the slots above)
}

PcgSolver::~PcgSolver() = default;

PcgSolver::View PcgSolver::view() {
  return {backend_,
          row_start_,
          column_,
          n_,
          r_.data(),
          z_.data(),
          p_.data(),
          q_.data(),
          partials_a_.data(),
          partials_b_.data(),
          scalars_.data(),
          level_offset_.data(),
          level_size_.data(),
          level_offset_.size(),
          backend_.is_cuda()};
}

// Sums the pairs of level 0 down to the last level (which the next kernel's threads finish).
void pcg_detail::reduce_levels(const View& v, double* partials) {
  for (std::size_t level = 1; level < v.levels; ++level) {
    const double* in = partials + 2 * v.level_offset[level - 1];
    double* out = partials + 2 * v.level_offset[level];
    const std::size_t in_size = v.level_size[level - 1];
    forall(v.backend, v.level_size[level], [=] COSIM_LAMBDA(std::size_t c) {
      double s0 = 0, s1 = 0;
      for (std::size_t k = c * chunk; k < chunk_end(c, in_size); ++k) {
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
  double *r = v.r, *z = v.z, *p = v.p, *partials = v.partials_a, *s = v.scalars;
  const std::size_t n = v.n;
  const double* last = v.last_level(partials);
  const std::size_t last_size = v.last_size();
  // r = b - A x, z = D^-1 r, p = z; partial sums of r.r, b.b.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double s0 = 0, s1 = 0;
    for (std::size_t i = c * rows_per_thread; i < rows_end(c, n); ++i) {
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
  reduce_levels(v, partials);
  forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
    double s0 = 0, s1 = 0;
    for (std::size_t k = 0; k < last_size; ++k) {
      s0 += last[2 * k];
      s1 += last[2 * k + 1];
    }
    s[rr] = s0;
    s[bb] = s1;
    s[threshold] = tolerance * tolerance * s1;
    s[converged_slot] = s0 <= s[threshold] ? 1 : 0;
    s[iterations] = 0;
  });
  // r . z into slot 0.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double s0 = 0;
    for (std::size_t i = c * rows_per_thread; i < rows_end(c, n); ++i) s0 += r[i] * z[i];
    partials[2 * c] = s0;
    partials[2 * c + 1] = 0;
  });
  reduce_levels(v, partials);
  forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
    double s0 = 0;
    for (std::size_t k = 0; k < last_size; ++k) s0 += last[2 * k];
    s[rz_slot] = s0;
  });
}

void pcg_detail::iterate(const View& v, const double* values, const double* inverse_diagonal,
                         double* x, int parity) {
  const std::int32_t *row_start = v.row_start, *column = v.column;
  double *r = v.r, *z = v.z, *p = v.p, *q = v.q, *s = v.scalars;
  double *partials_a = v.partials_a, *partials_b = v.partials_b;
  const std::size_t n = v.n;
  const double* last_a = v.last_level(partials_a);
  const double* last_b = v.last_level(partials_b);
  const std::size_t last_size = v.last_size();
  const int before = parity, after = 1 - parity;  // slots of the iteration before and this one
  // 1. q = A p and partial sums of p . q.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double s0 = 0;
    for (std::size_t i = c * rows_per_thread; i < rows_end(c, n); ++i) {
      double ap = 0;
      for (std::int32_t k = row_start[i]; k < row_start[i + 1]; ++k) ap += values[k] * p[column[k]];
      q[i] = ap;
      s0 += p[i] * ap;
    }
    partials_a[2 * c] = s0;
    partials_a[2 * c + 1] = 0;
  });
  reduce_levels(v, partials_a);
  const bool each = v.each_thread_finishes;
  if (!each)
    forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
      double unused;
      sum_pairs(last_a, last_size, s[pq], unused);
    });
  // 2. alpha (each thread sums the same partials in the same order); x, r, z; r.z and r.r.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double p_dot_q = 0, unused;
    if (each)
      sum_pairs(last_a, last_size, p_dot_q, unused);
    else
      p_dot_q = s[pq];
    // A converged (or broken-down) solve is frozen: the iterations left in the batch change
    // nothing.
    const double a =
        (s[converged_slot + before] != 0 || !(p_dot_q > 0)) ? 0.0 : s[rz_slot + before] / p_dot_q;
    if (c == 0) {
      if (each) s[pq] = p_dot_q;
      s[alpha] = a;
    }
    double s0 = 0, s1 = 0;
    for (std::size_t i = c * rows_per_thread; i < rows_end(c, n); ++i) {
      x[i] += a * p[i];
      r[i] -= a * q[i];
      z[i] = inverse_diagonal[i] * r[i];
      s0 += r[i] * z[i];
      s1 += r[i] * r[i];
    }
    partials_b[2 * c] = s0;
    partials_b[2 * c + 1] = s1;
  });
  reduce_levels(v, partials_b);
  if (!each)
    forall(v.backend, 1, [=] COSIM_LAMBDA(std::size_t) {
      sum_pairs(last_b, last_size, s[rz_total], s[rr_total]);
    });
  // 3. beta and the convergence test (each thread alike; thread 0 records them); p = z + beta p.
  forall(v.backend, v.level_size[0], [=] COSIM_LAMBDA(std::size_t c) {
    double r_dot_z = 0, r_dot_r = 0;
    if (each) {
      sum_pairs(last_b, last_size, r_dot_z, r_dot_r);
    } else {
      r_dot_z = s[rz_total];
      r_dot_r = s[rr_total];
    }
    const bool frozen = s[converged_slot + before] != 0 || s[alpha] == 0.0;
    const double b = frozen ? 0.0 : r_dot_z / s[rz_slot + before];
    if (c == 0) {
      s[beta] = b;
      s[rz_slot + after] = frozen ? s[rz_slot + before] : r_dot_z;
      s[converged_slot + after] = (frozen || r_dot_r <= s[threshold]) ? 1 : 0;
      if (!frozen) {
        s[rr] = r_dot_r;
        s[iterations] += 1;
      }
    }
    for (std::size_t i = c * rows_per_thread; i < rows_end(c, n); ++i) p[i] = z[i] + b * p[i];
  });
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
        for (int k = 0; k < check_every_; ++k) iterate(v, values, inverse_diagonal, x, k % 2);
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
      for (int k = 0; k < check_every_; ++k) iterate(v, values, inverse_diagonal, x, k % 2);
    done += check_every_;
    scalars_.copy_to_host(std::span<double>(host, scalar_count));
    if (host[converged_slot] != 0 || done >= max_iterations) {
      const double relative = host[bb] > 0 ? std::sqrt(host[rr] / host[bb]) : std::sqrt(host[rr]);
      if (host[converged_slot] == 0 || !(host[rr] <= host[threshold]))
        throw NumericalError(
            "conjugate gradients did not converge: relative residual " + with_unit(relative, "") +
            " after " + std::to_string(int(host[iterations])) + " iterations (tolerance " +
            with_unit(tolerance, "") + ", limit " + std::to_string(max_iterations) + ")");
      return {int(host[iterations]), relative};
    }
  }
}

}  // namespace cosim::fem
