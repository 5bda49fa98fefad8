// Jacobi-preconditioned conjugate gradients run by one cooperative team (cosim::Team): the whole
// loop, convergence test included, in one launch (one CUDA block on the GPU, the calling thread
// with OpenMP loops on the CPU). Chronopoulos-Gear form: one fused reduction (r.u, w.u, r.r)
// per iteration, so two barriers an iteration. Convergence is declared on the true residual.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cosim/core/host_device.hpp"
#include "cosim/core/team.hpp"

namespace cosim::fem {

// A CSR matrix of n rows on the team's backend.
struct CsrView {
  std::size_t n;
  const std::int32_t* row_start;
  const std::int32_t* column;
  const double* values;
};

// Row i of the matrix times v.
COSIM_HD inline double row_product(const CsrView& a, std::size_t i, const double* v) {
  double sum = 0;
  for (std::int32_t k = a.row_start[i]; k < a.row_start[i + 1]; ++k)
    sum += a.values[k] * v[a.column[k]];
  return sum;
}

// The team CG's work vectors, n values each (residual r, preconditioned residual u = D^-1 r,
// w = A u, search direction p, s = A p); they may live in the team's shared memory.
struct TeamPcgVectors {
  double *r, *u, *w, *p, *s;
};
inline constexpr int team_pcg_vector_count = 5;

struct TeamPcgResult {
  int iterations = 0;
  double relative_residual = 0;  // ||b - A x|| / ||b||, of the true residual when converged
  bool converged = false;
};

// Solves A x = b (A symmetric positive definite) to ||b - A x|| <= tolerance ||b||, x the
// initial guess on entry. x and b must be complete (team.sync() after writing them). Every
// thread returns the same result; on return x is complete for the team (a barrier was last).
// A recursive residual that meets the tolerance is checked against the true residual b - A x;
// where that one does not, CG restarts from it (within max_iterations in all).
COSIM_HD inline TeamPcgResult team_pcg(Team& team, const CsrView& a, const double* inverse_diagonal,
                                       const double* b, double* x, const TeamPcgVectors& v,
                                       double tolerance, int max_iterations) {
  const std::size_t n = a.n;
  double *r = v.r, *u = v.u, *w = v.w, *p = v.p, *s = v.s;
  TeamPcgResult result;
  // The true residual r = b - A x (and b . b).
  const Sums<2> first = team.sum<2>(n, [&](std::size_t i) {
    r[i] = b[i] - row_product(a, i, x);
    return Sums<2>{{r[i] * r[i], b[i] * b[i]}};
  });
  const double bb = first[1], threshold = tolerance * tolerance * bb;
  double rr = first[0];
  for (;;) {
    result.relative_residual = bb > 0 ? sqrt(rr / bb) : sqrt(rr);
    if (rr <= threshold) {
      result.converged = true;
      return result;
    }
    if (result.iterations >= max_iterations) return result;
    // (Re)start from the true residual: u = D^-1 r, w = A u.
    team.for_each(n, [&](std::size_t i) { u[i] = inverse_diagonal[i] * r[i]; });
    team.sync();
    const Sums<2> start = team.sum<2>(n, [&](std::size_t i) {
      w[i] = row_product(a, i, u);
      return Sums<2>{{r[i] * u[i], w[i] * u[i]}};
    });
    double gamma = start[0], delta = start[1];
    if (!(delta > 0)) return result;  // breakdown: not positive definite
    double alpha = gamma / delta, beta = 0;
    bool first_iteration = true;
    while (result.iterations < max_iterations) {
      team.for_each(n, [&](std::size_t i) {
        p[i] = first_iteration ? u[i] : u[i] + beta * p[i];
        s[i] = first_iteration ? w[i] : w[i] + beta * s[i];
        x[i] += alpha * p[i];
        r[i] -= alpha * s[i];
        u[i] = inverse_diagonal[i] * r[i];
      });
      team.sync();
      const Sums<3> sums = team.sum<3>(n, [&](std::size_t i) {
        w[i] = row_product(a, i, u);
        return Sums<3>{{r[i] * u[i], w[i] * u[i], r[i] * r[i]}};
      });
      ++result.iterations;
      first_iteration = false;
      rr = sums[2];
      result.relative_residual = bb > 0 ? sqrt(rr / bb) : sqrt(rr);
      if (rr <= threshold) break;
      const double gamma_next = sums[0];
      delta = sums[1];
      beta = gamma_next / gamma;
      const double denominator = delta - beta * gamma_next / alpha;
      if (!(denominator > 0)) return result;  // breakdown: not positive definite
      alpha = gamma_next / denominator;
      gamma = gamma_next;
    }
    if (!(rr <= threshold)) return result;  // the iteration limit
    // The recursive residual met the tolerance: check the true one (and restart from it if not).
    rr = team.sum<1>(n, [&](std::size_t i) {
      r[i] = b[i] - row_product(a, i, x);
      return Sums<1>{{r[i] * r[i]}};
    })[0];
  }
}

}  // namespace cosim::fem
