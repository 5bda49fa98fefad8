// The 2D cubic spline kernel of PHYSICS.md section 3 (support 2h) and its radial derivative.
#pragma once

#include "cosim/core/host_device.hpp"

namespace cosim::sph {

// W(r, h) = 10/(7 pi h^2) f(q), q = r/h; f = 1 - 1.5 q^2 + 0.75 q^3 (q < 1), 0.25 (2 - q)^3
// (1 <= q < 2: the cube, not the sixth power of the published codes), 0 beyond.
template <class Real>
struct CubicSpline {
  Real h;
  Real normalisation;                               // 10 / (7 pi h^2)
  Real inverse_h;                                   // 1 / h
  Real inner_gradient_scale, outer_gradient_scale;  // normalisation / h^2, -0.75 normalisation / h

  COSIM_HD explicit CubicSpline(Real smoothing_length)
      : h(smoothing_length),
        normalisation(Real(10) / (Real(7) * Real(3.14159265358979323846) * smoothing_length *
                                  smoothing_length)),
        inverse_h(Real(1) / smoothing_length),
        inner_gradient_scale(normalisation / (smoothing_length * smoothing_length)),
        outer_gradient_scale(Real(-0.75) * normalisation / smoothing_length) {}

  COSIM_HD Real support() const { return Real(2) * h; }

  COSIM_HD Real value(Real r) const { return value_at(r / h); }

  // W as a function of q = r / h.
  COSIM_HD Real value_at(Real q) const {
    if (q < Real(1)) return normalisation * (Real(1) - Real(1.5) * q * q + Real(0.75) * q * q * q);
    if (q < Real(2)) {
      const Real a = Real(2) - q;
      return normalisation * Real(0.25) * a * a * a;
    }
    return Real(0);
  }

  // dW/dr; the gradient with respect to x_i of W(|x_i - x_j|) is dW/dr (x_i - x_j) / r.
  COSIM_HD Real derivative(Real r) const {
    const Real q = r / h;
    if (q < Real(1)) return normalisation / h * (Real(-3) * q + Real(2.25) * q * q);
    if (q < Real(2)) {
      const Real a = Real(2) - q;
      return normalisation / h * Real(-0.75) * a * a;
    }
    return Real(0);
  }

  // (dW/dr) / r from q = r / h and 1 / r without a division: for q < 1 the polynomial's
  // dW/dr = normalisation / h (-3 q + 2.25 q^2) has the factor q = r / h, so dW/dr / r =
  // normalisation / h^2 (-3 + 2.25 q); for 1 <= q < 2 it takes the given 1 / r.
  COSIM_HD Real gradient_over_r(Real q, Real inverse_r) const {
    if (q < Real(1)) return inner_gradient_scale * (Real(-3) + Real(2.25) * q);
    if (q < Real(2)) {
      const Real a = Real(2) - q;
      return outer_gradient_scale * a * a * inverse_r;
    }
    return Real(0);
  }
};

}  // namespace cosim::sph
