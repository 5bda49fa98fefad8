// The cubic spline kernel: normalisation (integral over the plane), derivative against finite
// differences, and the lattice sums the SPH interpolation and gradient rely on.
#include <gtest/gtest.h>

#include <cmath>

#include "cosim/sph/kernel.hpp"

namespace cosim::sph {
namespace {

TEST(CubicSpline, IntegratesToOneOverThePlane) {
  // 2 pi int_0^2h W(r) r dr by composite Simpson with 20000 intervals; the (2 - q)^6 typo of the
  // published codes would give 0.82 here.
  for (double h : {1e-6, 1.5e-3, 2.0}) {
    const CubicSpline<double> w(h);
    const int n = 20000;
    const double step = 2 * h / n;
    double sum = 0;
    for (int k = 0; k <= n; ++k) {
      const double r = k * step, weight = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
      sum += weight * w.value(r) * r;
    }
    EXPECT_NEAR(2 * M_PI * sum * step / 3, 1.0, 1e-9) << "h = " << h;
  }
}

TEST(CubicSpline, ValueMatchesTheFormulaAndVanishesAtTheSupport) {
  const double h = 0.7;
  const CubicSpline<double> w(h);
  const double norm = 10 / (7 * M_PI * h * h);
  EXPECT_DOUBLE_EQ(w.value(0), norm);
  EXPECT_NEAR(w.value(1.5 * h), norm * 0.25 * 0.125, 1e-14 * norm);  // (2 - 1.5)^3 / 4
  EXPECT_NEAR(w.value(0.5 * h), norm * (1 - 1.5 * 0.25 + 0.75 * 0.125), 1e-14 * norm);
  EXPECT_EQ(w.value(2 * h), 0.0);
  EXPECT_EQ(w.derivative(2 * h), 0.0);
  EXPECT_NEAR(w.value(h * (1 - 1e-12)), w.value(h * (1 + 1e-12)), 1e-10 * norm);  // continuous
}

TEST(CubicSpline, DerivativeMatchesCentralDifferences) {
  const double h = 1.3e-5;
  const CubicSpline<double> w(h);
  for (double q = 0.05; q < 1.99; q += 0.07) {
    const double r = q * h, e = 1e-6 * h;
    const double numeric = (w.value(r + e) - w.value(r - e)) / (2 * e);
    EXPECT_NEAR(w.derivative(r), numeric, 1e-6 * std::abs(numeric) + 1e-9 * w.value(0) / h)
        << "q = " << q;
  }
}

// The division-free form the lean loops use: (dW/dr)/r from q and 1/r against the derivative
// divided by r, and W from q against W from r, across the support in both branches.
TEST(CubicSpline, GradientOverRWithoutDivisionMatchesTheDerivative) {
  const double h = 3.015e-6;
  const CubicSpline<double> w(h);
  const double scale = std::abs(w.derivative(h)) / h;
  for (double q = 0.013; q < 2.2; q += 0.031) {
    const double r = q * h;
    const double expected = w.derivative(r) / r;
    EXPECT_NEAR(w.gradient_over_r(r * w.inverse_h, 1 / r), expected,
                1e-14 * std::abs(expected) + 1e-15 * scale)
        << "q = " << q;
    EXPECT_NEAR(w.value_at(r * w.inverse_h), w.value(r), 1e-15 * w.value(0)) << "q = " << q;
  }
}

TEST(CubicSpline, FloatAgreesWithDouble) {
  const CubicSpline<double> wd(2e-6);
  const CubicSpline<float> wf(2e-6f);
  for (double q = 0; q < 2; q += 0.1) {
    const double r = q * 2e-6;
    EXPECT_NEAR(wf.value(float(r)), wd.value(r), 1e-5 * wd.value(0));
    EXPECT_NEAR(wf.derivative(float(r)), wd.derivative(r), 1e-5 * std::abs(wd.derivative(2e-6)));
  }
}

// Lattice sums for an interior particle of a square lattice (spacing dx, V = dx^2):
// sum V W = 1 and sum V (x_j - x_i) (x) grad_i W = I, the consistency of interpolation and of
// the SPH gradient. The cubic spline is not exactly consistent on a lattice: at h = 1.5 dx the
// sums are 1.0034 and 1.0067 (computed independently in docs/sph.md); we check those bounds.
TEST(CubicSpline, LatticeSumsAreConsistentForInteriorParticles) {
  struct Case {
    double h_over_dx, interpolation_error, gradient_error;
  };
  for (const Case c : {Case{1.2, 3e-4, 1e-2}, Case{1.5, 4e-3, 7e-3}, Case{2.0, 1e-4, 1e-3}}) {
    const double dx = 2.5e-6, h = c.h_over_dx * dx, volume = dx * dx;
    const CubicSpline<double> w(h);
    double sum = 0, gxx = 0, gxy = 0, gyx = 0, gyy = 0, gx = 0, gy = 0;
    for (int j = -6; j <= 6; ++j)
      for (int i = -6; i <= 6; ++i) {
        const double rx = i * dx, ry = j * dx, r = std::hypot(rx, ry);  // x_j - x_i
        sum += volume * w.value(r);
        if (r == 0) continue;
        const double dw = w.derivative(r) / r;
        const double grad_x = -dw * rx, grad_y = -dw * ry;  // grad_i W, x_i - x_j = -(rx, ry)
        gxx += volume * rx * grad_x;
        gxy += volume * rx * grad_y;
        gyx += volume * ry * grad_x;
        gyy += volume * ry * grad_y;
        gx += volume * grad_x;
        gy += volume * grad_y;
      }
    EXPECT_NEAR(sum, 1.0, c.interpolation_error) << "h/dx = " << c.h_over_dx;
    EXPECT_NEAR(gxx, 1.0, c.gradient_error) << "h/dx = " << c.h_over_dx;
    EXPECT_NEAR(gyy, 1.0, c.gradient_error) << "h/dx = " << c.h_over_dx;
    EXPECT_NEAR(gxy, 0.0, 1e-12);
    EXPECT_NEAR(gyx, 0.0, 1e-12);
    EXPECT_NEAR(gx * h, 0.0, 1e-12);  // the gradient of a constant vanishes (symmetry)
    EXPECT_NEAR(gy * h, 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace cosim::sph
