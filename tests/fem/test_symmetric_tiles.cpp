// The tiled symmetric mat-vec of the dense solver (symmetric_tiles.hpp) alone, against a plain
// dense product computed here: random symmetric matrices of sizes 1, exactly one tile, one tile
// plus one, and several tiles with a ragged last block, for every tile edge, with and without the
// fused dot products and the row correction; on each backend.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "backend_params.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/fem/symmetric_tiles.hpp"

using namespace cosim::fem;

namespace {

class SymmetricTilesTest : public cosim::testing::OnEachBackend {};

std::vector<double> random_values(std::size_t count, std::mt19937_64& random) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<double> v(count);
  for (double& x : v) x = uniform(random);
  return v;
}

// A random symmetric n x n matrix, rows of n (upper triangle drawn, mirrored).
std::vector<double> random_symmetric(std::size_t n, std::mt19937_64& random) {
  std::vector<double> A = random_values(n * n, random);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < i; ++j) A[i * n + j] = A[j * n + i];
  return A;
}

struct Result {
  std::vector<double> x, fused;
};

// x = A b - R^T w (R: k rows of n, w = F b with F: k rows of n, both fused in the two launches),
// by the tiles on `backend`; k = 0 gives plain A b.
Result tiled(const cosim::Backend& backend, const std::vector<double>& A, std::size_t n,
             std::size_t edge, const std::vector<double>& b, const std::vector<double>& F,
             const std::vector<double>& R, std::size_t k, std::size_t k_max) {
  const std::vector<double> packed = pack_symmetric_tiles(A, n, n, edge);
  EXPECT_EQ(packed.size(), symmetric_tile_values(n, edge));
  cosim::DeviceArray<double> tiles(backend, std::span<const double>(packed)),
      device_b(backend, std::span<const double>(b)),
      partial(backend, symmetric_tile_partials(n, edge)), x(backend, n),
      fused_rows(backend, std::max<std::size_t>(1, k_max * n)),
      correction_rows(backend, std::max<std::size_t>(1, k_max * n)),
      weight(backend, std::max<std::size_t>(1, k_max));
  fused_rows.set_zero();
  correction_rows.set_zero();
  if (k > 0) {
    std::vector<double> padded_F(k_max * n, 0.0), padded_R(k_max * n, 0.0);
    std::copy(F.begin(), F.end(), padded_F.begin());
    std::copy(R.begin(), R.end(), padded_R.begin());
    fused_rows.copy_from_host(std::span<const double>(padded_F));
    correction_rows.copy_from_host(std::span<const double>(padded_R));
  }
  const std::uint32_t count_value = std::uint32_t(k);
  cosim::DeviceArray<std::uint32_t> count(backend, std::span<const std::uint32_t>(&count_value, 1));
  const SymmetricTiles view{n, edge, (n + edge - 1) / edge, tiles.data()};
  symmetric_tile_products(backend, view, device_b.data(), partial.data(),
                          {fused_rows.data(), count.data(), k_max, weight.data()});
  symmetric_tile_sums(backend, view, partial.data(), x.data(),
                      {correction_rows.data(), weight.data(), count.data()});
  Result out{x.to_host(), weight.to_host()};
  out.fused.resize(k);
  return out;
}

// The same by plain loops over the full matrix.
Result plain(const std::vector<double>& A, std::size_t n, const std::vector<double>& b,
             const std::vector<double>& F, const std::vector<double>& R, std::size_t k) {
  Result out{std::vector<double>(n, 0.0), std::vector<double>(k, 0.0)};
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t j = 0; j < n; ++j) out.fused[a] += F[a * n + j] * b[j];
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) out.x[i] += A[i * n + j] * b[j];
    for (std::size_t a = 0; a < k; ++a) out.x[i] -= R[a * n + i] * out.fused[a];
  }
  return out;
}

// max |got - expected| / (max |expected| + tiny).
double relative_error(const std::vector<double>& got, const std::vector<double>& expected) {
  double error = 0, scale = 1e-300;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    error = std::max(error, std::abs(got[i] - expected[i]));
    scale = std::max(scale, std::abs(expected[i]));
  }
  return error / scale;
}

}  // namespace

TEST_P(SymmetricTilesTest, MatchesThePlainProductForEveryShape) {
  COSIM_SKIP_WITHOUT_GPU();
  std::mt19937_64 random(20261213);
  for (std::size_t edge : symmetric_tile_edges)
    for (std::size_t n : {std::size_t(1), edge - 1, edge, edge + 1, 3 * edge + 7}) {
      const std::vector<double> A = random_symmetric(n, random), b = random_values(n, random);
      const std::vector<double> none;
      const double error = relative_error(tiled(backend(), A, n, edge, b, none, none, 0, 0).x,
                                          plain(A, n, b, none, none, 0).x);
      EXPECT_LT(error, 1e-14) << "edge " << edge << ", n = " << n;
    }
}

TEST_P(SymmetricTilesTest, FusedRowsAndCorrection) {
  COSIM_SKIP_WITHOUT_GPU();
  std::mt19937_64 random(7);
  for (std::size_t edge : symmetric_tile_edges) {
    const std::size_t n = 2 * edge + 5, k_max = 5;
    for (std::size_t k : {std::size_t(0), std::size_t(3), k_max}) {
      const std::vector<double> A = random_symmetric(n, random), b = random_values(n, random),
                                F = random_values(k * n, random), R = random_values(k * n, random);
      const Result got = tiled(backend(), A, n, edge, b, F, R, k, k_max);
      const Result expected = plain(A, n, b, F, R, k);
      EXPECT_LT(relative_error(got.x, expected.x), 1e-14) << "edge " << edge << ", k = " << k;
      EXPECT_LT(relative_error(got.fused, expected.fused), 1e-14)
          << "edge " << edge << ", k = " << k;
    }
  }
}

TEST_P(SymmetricTilesTest, EntryReadsBothTriangles) {
  COSIM_SKIP_WITHOUT_GPU();
  std::mt19937_64 random(11);
  const std::size_t n = 45, edge = 16;
  const std::vector<double> A = random_symmetric(n, random);
  const std::vector<double> packed = pack_symmetric_tiles(A, n, n, edge);
  const SymmetricTiles view{n, edge, (n + edge - 1) / edge, packed.data()};
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) ASSERT_EQ(view.entry(i, j), A[i * n + j]) << i << ", " << j;
  EXPECT_THROW(pack_symmetric_tiles(A, n, n, 24), cosim::InputError);
}

COSIM_INSTANTIATE_ON_EACH_BACKEND(SymmetricTilesTest);
