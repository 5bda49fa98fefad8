// Johnson-Cook flow stress and the radial return with a safeguarded Newton solve, always in
// double precision (also in the float build), host and device.
#pragma once

#include "cosim/core/host_device.hpp"
#include "cosim/sph/math.hpp"

namespace cosim::sph {

struct JohnsonCook {
  double A = 852e6;                    // [Pa] initial yield stress
  double B = 338e6;                    // [Pa] hardening modulus
  double C = 0.02754;                  // [-] strain-rate sensitivity
  double m = 0.5961;                   // [-] exponent of the temperature term
  double n = 0.148;                    // [-] exponent of the strain term
  double reference_temperature = 300;  // Tr [K]
  double melting_temperature = 1836;   // Tm [K]
  double reference_strain_rate = 1;    // eps0_dot [1/s]
};

// (T - Tr) / (Tm - Tr) clamped to [0, 1]: below Tr the term would be pow() of a negative number.
COSIM_HD inline double homologous_temperature(const JohnsonCook& jc, double temperature) {
  const double t = (temperature - jc.reference_temperature) /
                   (jc.melting_temperature - jc.reference_temperature);
  return t < 0 ? 0 : (t > 1 ? 1 : t);
}

// sigma_y = (A + B epsp^n) (1 + C ln(max(rate / rate0, 1))) (1 - That^m) [Pa].
COSIM_HD inline double flow_stress(const JohnsonCook& jc, double plastic_strain,
                                   double plastic_strain_rate, double temperature) {
  const double ratio = plastic_strain_rate / jc.reference_strain_rate;
  const double rate_term = 1 + jc.C * (ratio > 1 ? logarithm(ratio) : 0.0);
  const double that = homologous_temperature(jc, temperature);
  const double thermal_term = 1 - (that > 0 ? power(that, jc.m) : 0.0);
  const double strain_term = jc.A + (plastic_strain > 0 ? jc.B * power(plastic_strain, jc.n) : 0.0);
  return strain_term * rate_term * thermal_term;
}

struct ReturnResult {
  double plastic_increment = 0;  // dEp >= 0
  double flow_stress = 0;        // sigma_y at the end of the step [Pa]
  int iterations = 0;
};

// Solves q_trial - 3 G dEp = sigma_y(epsp + dEp, dEp / dt, T) for dEp in [0, q_trial / (3G)]:
// Newton steps (in ln dEp) kept inside a shrinking bracket, bisection when a step leaves it. The
// caller checked q_trial > sigma_y(epsp, rate0, T), so the root exists and is unique (the right
// side grows with dEp, the left side falls).
COSIM_HD inline ReturnResult radial_return(const JohnsonCook& jc, double q_trial,
                                           double shear_modulus, double plastic_strain, double dt,
                                           double temperature) {
  const double three_g = 3 * shear_modulus;
  double low = 0, high = q_trial / three_g;
  const double that = homologous_temperature(jc, temperature);
  const double thermal_term = 1 - (that > 0 ? power(that, jc.m) : 0.0);
  // Start from the rate-independent answer (q* - sigma_y(epsp, rate0, T)) / 3G, above the root.
  const double static_stress =
      (jc.A + (plastic_strain > 0 ? jc.B * power(plastic_strain, jc.n) : 0.0)) * thermal_term;
  double x = (q_trial - static_stress) / three_g;
  if (!(x > low && x < high)) x = 0.5 * high;
  ReturnResult result;
  for (int iteration = 1; iteration <= 60; ++iteration) {
    const double strain = plastic_strain + x;
    const double ratio = x / (dt * jc.reference_strain_rate);
    const double rate_term = 1 + jc.C * (ratio > 1 ? logarithm(ratio) : 0.0);
    const double strain_power = strain > 0 ? power(strain, jc.n) : 0.0;
    const double strain_term = jc.A + jc.B * strain_power;
    const double sigma = strain_term * rate_term * thermal_term;
    const double residual = q_trial - three_g * x - sigma;
    result.iterations = iteration;
    if ((residual < 0 ? -residual : residual) <= 1e-14 * q_trial) break;  // converged
    if (residual > 0)
      low = x;
    else
      high = x;
    const double d_strain = strain > 0 ? jc.B * jc.n * strain_power / strain : 0.0;
    const double d_rate = ratio > 1 ? jc.C / x : 0.0;
    const double slope = -three_g - (d_strain * rate_term + strain_term * d_rate) * thermal_term;
    // Newton in ln(dEp): the strain term (epsp + x)^n and the rate term ln(x / dt) are smooth
    // in ln x, where plain Newton in x crawls (infinite slope of x^n at 0, curvature of ln x).
    const double log_step = -residual / (x * slope);
    double next = log_step < 30 ? x * exponential(log_step) : high;
    // Outside the bracket: bisect in ln x (the root may lie decades below the start).
    if (!(next > low && next < high)) next = low > 0 ? square_root(low * high) : 1e-3 * high;
    result.iterations = iteration;
    const double change = next > x ? next - x : x - next;
    x = next;
    // Converged when the step is below 1e-13 of the strain (a few Newton steps).
    if (change <= 1e-13 * (plastic_strain + x) + 1e-300 || high - low <= 1e-15 * high) break;
  }
  result.plastic_increment = x;
  result.flow_stress = q_trial - three_g * x;
  return result;
}

}  // namespace cosim::sph
