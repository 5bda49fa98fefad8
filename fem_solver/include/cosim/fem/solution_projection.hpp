// Initial guesses for a sequence of solves with one SPD matrix A (the implicit steps of a
// window), by projection onto the previous solutions (P. F. Fischer, "Projection techniques for
// iterative solution of Ax = b with successive right-hand sides", CMAME 163, 1998): keep an
// A-orthonormal basis x_k of earlier solutions (with A x_k); the guess sum_k (x_k . b) x_k is
// the best approximation of A^-1 b in their span in the A-norm. Written once against cosim::Team.
#pragma once

#include <cmath>
#include <cstddef>

#include "cosim/core/host_device.hpp"
#include "cosim/core/team.hpp"
#include "cosim/fem/team_pcg.hpp"

namespace cosim::fem {

inline constexpr int projection_max_vectors = team_max_sums;

struct ProjectionBasis {
  std::size_t n;
  int capacity;  // vectors kept, at most projection_max_vectors
  double* x;     // projection_max_vectors * n: the A-orthonormal vectors, one after another
  double* ax;    // A times each of them
};

// guess = sum over the first `count` vectors of (x_k . b) x_k. b must be complete.
COSIM_HD inline void projection_guess(Team& team, const ProjectionBasis& basis, int count,
                                      const double* b, double* guess) {
  const std::size_t n = basis.n;
  const double* x = basis.x;
  const Sums<projection_max_vectors> c = team.sum<projection_max_vectors>(n, [&](std::size_t i) {
    Sums<projection_max_vectors> s;
    for (int k = 0; k < projection_max_vectors; ++k)
      s[k] = k < count ? x[std::size_t(k) * n + i] * b[i] : 0.0;
    return s;
  });
  team.for_each(n, [&](std::size_t i) {
    double value = 0;
    for (int k = 0; k < count; ++k) value += c[k] * x[std::size_t(k) * n + i];
    guess[i] = value;
  });
}

// Appends v (complete; overwritten) made A-orthogonal to the first `count` vectors and
// A-normalised (av: n values of scratch); returns the new count (count itself when nothing
// independent is left, or when the basis is full).
COSIM_HD inline int projection_add(Team& team, const CsrView& a, const ProjectionBasis& basis,
                                   int count, double* v, double* av) {
  if (count >= basis.capacity) return count;
  const std::size_t n = basis.n;
  const double *x = basis.x, *ax = basis.ax;
  // (A x_k) . v for every k, and A v, in one pass.
  const Sums<projection_max_vectors> c = team.sum<projection_max_vectors>(n, [&](std::size_t i) {
    av[i] = row_product(a, i, v);
    Sums<projection_max_vectors> s;
    for (int k = 0; k < projection_max_vectors; ++k)
      s[k] = k < count ? ax[std::size_t(k) * n + i] * v[i] : 0.0;
    return s;
  });
  const double norm2 = team.sum<1>(n, [&](std::size_t i) {
    for (int k = 0; k < count; ++k) {
      v[i] -= c[k] * x[std::size_t(k) * n + i];
      av[i] -= c[k] * ax[std::size_t(k) * n + i];
    }
    return Sums<1>{{v[i] * av[i]}};
  })[0];
  if (!(norm2 > 0)) return count;
  const double scale = 1 / sqrt(norm2);
  double *x_new = basis.x + std::size_t(count) * n, *ax_new = basis.ax + std::size_t(count) * n;
  team.for_each(n, [&](std::size_t i) {
    x_new[i] = v[i] * scale;
    ax_new[i] = av[i] * scale;
  });
  return count + 1;
}

}  // namespace cosim::fem
