// The dense solver's setup (host inverse, tiled, upload), its per-window Woodbury correction (a
// k x k Gauss-Jordan in one team) and its per-solve tiled mat-vec, written once for CPU and CUDA.
#include "cosim/fem/dense_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/team.hpp"
#include "cosim/core/units.hpp"
#include "cosim/core/wall_clock.hpp"
#include "cosim/fem/dense_inverse.hpp"

#if defined(__CUDACC__)
#include <cuda_runtime.h>
#endif

namespace cosim::fem {

// The kernels as free functions over raw pointers (nvcc's extended lambdas may not be defined
// in private member functions).
namespace dense_detail {

// The correction's arrays: Z^T (row a = S0^-1[P_a, :]) and W (k_max rows of n each), the rows P.
struct Operator {
  std::size_t n;
  SymmetricTiles inverse;
  double* z_rows;              // k_max x n
  double* w_rows;              // k_max x n
  const std::uint32_t* row;    // the rows P of the correction
  const std::uint32_t* count;  // k
};

// Z^T[a][j] = S0^-1[P_a][j], read from the tiles.
void gather_rows(const Backend& backend, Operator op, std::size_t k) {
  forall(backend, k * op.n, [=] COSIM_LAMBDA(std::size_t index) {
    const std::size_t a = index / op.n, j = index % op.n;
    op.z_rows[index] = op.inverse.entry(op.row[a], j);
  });
}

// G = [I + U C | U] (k x 2k, row-major), C[c][b] = S0^-1[P_c][P_b] = Z^T[c][P_b].
void build_augmented(const Backend& backend, Operator op, std::size_t k, const double* low_rank,
                     double* augmented) {
  forall(backend, k * k, [=] COSIM_LAMBDA(std::size_t index) {
    const std::size_t a = index / k, b = index % k;
    double sum = a == b ? 1.0 : 0.0;
    for (std::size_t c = 0; c < k; ++c)
      sum += low_rank[a * k + c] * op.z_rows[c * op.n + op.row[b]];
    augmented[a * 2 * k + b] = sum;
    augmented[a * 2 * k + k + b] = low_rank[a * k + b];
  });
}

struct GaussJordan {
  std::size_t k;
  double* augmented;    // k x 2k
  double* scratch;      // 5k: pivot keys, their rows (as doubles), the pivot row, column factors
  double* status;       // [0] 1 when a pivot was zero or not finite, [1] the column
  bool in_team_memory;  // work on a copy of augmented and scratch in the team's shared memory
};

// The team memory that Gauss-Jordan on a copy asks for: [A | B] and its scratch.
inline std::size_t gauss_jordan_bytes(std::size_t k) {
  return (2 * k * k + 5 * k) * sizeof(double);
}

// Up to this many entries per team index in Gauss-Jordan's long loops: on the CPU they then stay
// below the team's OpenMP threshold for the k of a tool (an OpenMP region per column costs more
// than the column's work, and far more on a loaded machine); on the GPU ~1,000 indices remain.
inline constexpr unsigned gauss_jordan_span = 8;

// f(e) for e in [0, n), each team index taking up to gauss_jordan_span of them, n / span apart.
template <class F>
COSIM_HD void strided_for_each(const Team& team, std::size_t n, F&& f) {
  const std::size_t groups = (n + gauss_jordan_span - 1) / gauss_jordan_span;
  team.for_each(groups, [&](std::size_t g) {
    for (std::size_t e = g; e < n; e += groups) f(e);
  });
}

// Gauss-Jordan elimination with partial pivoting of the left block of [A | B] in one team:
// leaves A^-1 B in the right block. The pivot is the largest |entry| of the column on or below
// the diagonal (the first such row on ties: a tree of pairs keeps the left one), found by a
// reduction tree; decisions are taken on values every thread reads after a sync.
void gauss_jordan(const Backend& backend, GaussJordan g) {
  const std::size_t shared_bytes = g.in_team_memory ? gauss_jordan_bytes(g.k) : 0;
  run_team(backend, team_max_threads, shared_bytes, [=] COSIM_LAMBDA(Team & team) {
    const std::size_t k = g.k, width = 2 * k;
    double* G = g.augmented;
    double* scratch = g.scratch;
    if (g.in_team_memory) {
      G = static_cast<double*>(team.shared_memory());
      scratch = G + k * width;
      strided_for_each(team, k * width, [&](std::size_t e) { G[e] = g.augmented[e]; });
      team.sync();
    }
    double *key = scratch, *where = scratch + k, *pivot_row = scratch + 2 * k,
           *column_factor = scratch + 4 * k;
    bool singular = false;
    std::size_t p = 0;
    for (; p < k; ++p) {
      const std::size_t m = k - p;
      team.for_each(m, [&](std::size_t r) {
        key[r] = fabs(G[(p + r) * width + p]);
        where[r] = double(p + r);
      });
      team.sync();
      std::size_t half = 1;
      while (half < m) half *= 2;
      for (half /= 2; half >= 1; half /= 2) {
        team.for_each(half, [&](std::size_t r) {
          if (r + half < m && key[r + half] > key[r]) {
            key[r] = key[r + half];
            where[r] = where[r + half];
          }
        });
        team.sync();
      }
      const auto r = std::size_t(where[0]);
      const double pivot = G[r * width + p];
      if (!(fabs(pivot) > 0) || pivot - pivot != 0) {  // zero, or inf / NaN (x - x is NaN)
        singular = true;
        break;
      }
      // Swap rows p and r; the pivot row scaled by 1 / pivot.
      team.for_each(width - p, [&](std::size_t c) {
        const std::size_t j = p + c;
        const double pivot_value = G[r * width + j];
        if (r != p) G[r * width + j] = G[p * width + j];
        G[p * width + j] = pivot_value;
        pivot_row[j] = pivot_value / pivot;
      });
      team.sync();
      team.for_each(k, [&](std::size_t i) { column_factor[i] = i == p ? 0.0 : G[i * width + p]; });
      team.sync();
      // Eliminate column p from every other row (columns right of p: column p is not read again);
      // each index takes up to 8 columns of a row, `groups` apart (neighbouring indices,
      // neighbouring columns).
      const unsigned groups = unsigned(width - p - 1 + gauss_jordan_span - 1) / gauss_jordan_span;
      team.for_each(k * groups, [&](std::size_t e) {
        const unsigned i = unsigned(e) / groups;
        const double factor = column_factor[i];
        for (unsigned j = unsigned(p) + 1 + unsigned(e) % groups; j < width; j += groups) {
          if (i == p)
            G[i * width + j] = pivot_row[j];
          else
            G[i * width + j] -= factor * pivot_row[j];
        }
      });
      team.sync();
    }
    if (g.in_team_memory) {  // the right block back: A^-1 B
      strided_for_each(team, k * k, [&](std::size_t e) {
        const std::size_t at = (e / k) * width + k + e % k;
        g.augmented[at] = G[at];
      });
    }
    if (team.leader()) {
      g.status[0] = singular ? 1.0 : 0.0;
      g.status[1] = double(p);
    }
  });
}

// No correction from now on (k = 0), without a host copy.
void clear_count(const Backend& backend, std::uint32_t* count) {
  forall(backend, 1, [=] COSIM_LAMBDA(std::size_t) { count[0] = 0; });
}

// W[a][j] = sum_b M[a][b] Z^T[b][j], M = the right block of G.
void fold_correction(const Backend& backend, Operator op, std::size_t k, const double* augmented) {
  forall(backend, op.n * k, [=] COSIM_LAMBDA(std::size_t index) {
    const std::size_t j = index / k, a = index % k;
    double sum = 0;
    for (std::size_t b = 0; b < k; ++b)
      sum += augmented[a * 2 * k + k + b] * op.z_rows[b * op.n + j];
    op.w_rows[a * op.n + j] = sum;
  });
}

}  // namespace dense_detail

std::size_t DenseSolver::memory_bytes(std::size_t n, std::size_t max_update_rows,
                                      unsigned tile_edge) {
  const std::size_t doubles = symmetric_tile_values(n, tile_edge) + 2 * max_update_rows * n +
                              symmetric_tile_partials(n, tile_edge) + max_update_rows;
  return doubles * sizeof(double);
}

DenseSolver::DenseSolver(const Backend& backend, std::span<const std::int32_t> row_start,
                         std::span<const std::int32_t> column, std::span<const double> values,
                         std::size_t max_update_rows, std::size_t memory_limit, unsigned tile_edge)
    : backend_(backend),
      n_(row_start.size() - 1),
      k_max_(max_update_rows),
      edge_(tile_edge != 0 ? tile_edge : default_symmetric_tile_edge) {
  check_symmetric_tile_edge(edge_);
  const std::size_t bytes = memory_bytes(n_, k_max_, unsigned(edge_));
  if (bytes > memory_limit) {
    throw InputError(
        "solver = \"dense\" needs " + with_unit(double(bytes), "B") +
        " for the dense operator of this mesh (" + count_text(double(n_)) +
        " rows: the upper-triangular tiles of the inverse and " + std::to_string(2 * k_max_) +
        " rows of the contact correction), above the limit fem.dense_memory_limit = " +
        with_unit(double(memory_limit), "B") + "; use solver = \"cg\" or raise the limit");
  }
  const auto start = WallClock::now();
  const std::vector<double> inverse = dense_inverse(row_start, column, values, n_);
  const std::vector<double> packed = pack_symmetric_tiles(inverse, n_, n_, edge_);
  setup_seconds_ = seconds_since(start);
  tiles_ = DeviceArray<double>(backend, std::span<const double>(packed.data(), packed.size()));
  correction_ = DeviceArray<double>(backend, 2 * k_max_ * n_);
  partial_ = DeviceArray<double>(backend, symmetric_tile_partials(n_, edge_));
  weight_ = DeviceArray<double>(backend, k_max_);
  row_ = DeviceArray<std::uint32_t>(backend, k_max_ + 1);
  row_.set_zero();
  augmented_ = DeviceArray<double>(backend, 2 * k_max_ * k_max_);
  pivot_scratch_ = DeviceArray<double>(backend, 5 * k_max_);
  status_ = DeviceArray<double>(backend, 2);
}

bool DenseSolver::persist_in_l2() {
#if defined(__CUDACC__)
  if (!backend_.is_cuda() || tiles_.size() == 0) return false;
  int persisting = 0, window = 0;
  if (cudaDeviceGetAttribute(&persisting, cudaDevAttrMaxPersistingL2CacheSize, backend_.device()) !=
          cudaSuccess ||
      cudaDeviceGetAttribute(&window, cudaDevAttrMaxAccessPolicyWindowSize, backend_.device()) !=
          cudaSuccess ||
      persisting <= 0 || window <= 0) {
    (void)cudaGetLastError();  // unsupported: harmless, nothing set
    return false;
  }
  const std::size_t bytes = std::min(tiles_.size() * sizeof(double), std::size_t(window));
  const std::size_t set_aside = std::min(bytes, std::size_t(persisting));
  cudaStreamAttrValue value{};
  value.accessPolicyWindow.base_ptr = const_cast<double*>(tiles_.data());
  value.accessPolicyWindow.num_bytes = bytes;
  value.accessPolicyWindow.hitRatio = float(double(set_aside) / double(bytes));
  value.accessPolicyWindow.hitProp = cudaAccessPropertyPersisting;
  value.accessPolicyWindow.missProp = cudaAccessPropertyStreaming;
  if (cudaDeviceSetLimit(cudaLimitPersistingL2CacheSize, set_aside) != cudaSuccess ||
      cudaStreamSetAttribute(static_cast<cudaStream_t>(backend_.stream()),
                             cudaStreamAttributeAccessPolicyWindow, &value) != cudaSuccess) {
    (void)cudaGetLastError();
    return false;
  }
  l2_window_bytes_ = bytes;
  l2_hit_ratio_ = value.accessPolicyWindow.hitRatio;
  return true;
#else
  return false;
#endif
}

void DenseSolver::apply_l2_window(void* graph_handle) const {
#if defined(__CUDACC__)
  if (l2_window_bytes_ == 0 || graph_handle == nullptr) return;
  auto graph = static_cast<cudaGraph_t>(graph_handle);
  std::size_t count = 0;
  COSIM_CUDA_CHECK(cudaGraphGetNodes(graph, nullptr, &count));
  std::vector<cudaGraphNode_t> nodes(count);
  COSIM_CUDA_CHECK(cudaGraphGetNodes(graph, nodes.data(), &count));
  cudaKernelNodeAttrValue value{};
  value.accessPolicyWindow.base_ptr = const_cast<double*>(tiles_.data());
  value.accessPolicyWindow.num_bytes = l2_window_bytes_;
  value.accessPolicyWindow.hitRatio = float(l2_hit_ratio_);
  value.accessPolicyWindow.hitProp = cudaAccessPropertyPersisting;
  value.accessPolicyWindow.missProp = cudaAccessPropertyStreaming;
  for (cudaGraphNode_t node : nodes) {
    cudaGraphNodeType type;
    COSIM_CUDA_CHECK(cudaGraphNodeGetType(node, &type));
    if (type == cudaGraphNodeTypeKernel)
      COSIM_CUDA_CHECK(
          cudaGraphKernelNodeSetAttribute(node, cudaKernelNodeAttributeAccessPolicyWindow, &value));
  }
#else
  (void)graph_handle;
#endif
}

DenseSolver::~DenseSolver() {
#if defined(__CUDACC__)
  if (l2_window_bytes_ == 0) return;
  // No window on the stream any more (it would point at freed memory), persisting lines normal.
  cudaStreamAttrValue value{};
  value.accessPolicyWindow.num_bytes = 0;
  (void)cudaStreamSetAttribute(static_cast<cudaStream_t>(backend_.stream()),
                               cudaStreamAttributeAccessPolicyWindow, &value);
  (void)cudaCtxResetPersistingL2Cache();
  (void)cudaDeviceSetLimit(cudaLimitPersistingL2CacheSize, 0);
  (void)cudaGetLastError();
#endif
}

SymmetricTiles DenseSolver::tiles() const {
  return {n_, edge_, (n_ + edge_ - 1) / edge_, tiles_.data()};
}

dense_detail::Operator DenseSolver::view() const {
  double* z = const_cast<double*>(correction_.data());
  return {n_, tiles(), z, z + k_max_ * n_, row_.data() + 1, row_.data()};
}

const std::uint32_t* DenseSolver::begin_update(std::span<const std::uint32_t> rows) {
  const std::size_t k = rows.size();
  if (k > k_max_)
    throw InternalError("DenseSolver::begin_update: " + std::to_string(k) + " rows for at most " +
                        std::to_string(k_max_));
  std::vector<std::uint32_t> count_and_rows(k_max_ + 1, 0);
  count_and_rows[0] = std::uint32_t(k);
  for (std::size_t a = 0; a < k; ++a) {
    if (rows[a] >= n_) throw InternalError("DenseSolver::begin_update: row out of range");
    count_and_rows[a + 1] = rows[a];
  }
  row_.copy_from_host(std::span<const std::uint32_t>(count_and_rows.data(), count_and_rows.size()));
  k_ = k;
  return row_.data() + 1;
}

void DenseSolver::finish_update(const double* low_rank) {
  const std::size_t k = k_;
  if (k == 0) return;
  const dense_detail::Operator op = view();
  dense_detail::gather_rows(backend_, op, k);
  dense_detail::build_augmented(backend_, op, k, low_rank, augmented_.data());
  // On a copy in the team's shared memory where it fits on the GPU (k <= 118 on the H100); on the
  // CPU always (team memory is host memory there: the copy costs 2k^2 against the k^3 work, and
  // the CPU runs the path the GPU runs for small k).
  const bool in_team_memory =
      !backend_.is_cuda() || dense_detail::gauss_jordan_bytes(k) <= team_max_shared_bytes(backend_);
  dense_detail::gauss_jordan(
      backend_, {k, augmented_.data(), pivot_scratch_.data(), status_.data(), in_team_memory});
  double status[2];
  status_.copy_to_host(std::span<double>(status, 2));
  if (status[0] != 0) {
    dense_detail::clear_count(backend_, row_.data());  // no correction rather than a stale one
    k_ = 0;
    char message[300];
    std::snprintf(message, sizeof message,
                  "dense solver: the contact correction I + U C (%zu x %zu) is singular at "
                  "column %d (zero or non-finite pivot)",
                  k, k, int(status[1]));
    throw NumericalError(message);
  }
  dense_detail::fold_correction(backend_, op, k, augmented_.data());
}

void DenseSolver::solve(const double* b, double* x) const {
  const dense_detail::Operator op = view();
  double* partial = const_cast<double*>(partial_.data());
  double* weight = const_cast<double*>(weight_.data());
  symmetric_tile_products(backend_, op.inverse, b, partial, {op.w_rows, op.count, k_max_, weight});
  symmetric_tile_sums(backend_, op.inverse, partial, x, {op.z_rows, weight, op.count});
}

}  // namespace cosim::fem
