// A block deformed homogeneously at constant strain rate, driven by prescribed-velocity layers:
// the elastic stress against Hooke's law in plane strain, and the plastic flow stress and the
// adiabatic temperature against a separately integrated Johnson-Cook material point.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cosim/sph/johnson_cook.hpp"
#include "cosim/sph/solver.hpp"
#include "scene_text.hpp"

namespace cosim::sph {
namespace {

constexpr double dx = 1e-5;            // [m]
constexpr double half_side = 13 * dx;  // interior 18 dx wide, 5 driven layers on each side
constexpr double driven_from = 8.5 * dx;

// G = [gxx, gxy, gyx, gyy] drives the layers |x| or |y| > 8.5 dx and sets the initial velocity.
std::string scene(const std::string& gradient, double end, bool plastic) {
  std::string text =
      "name = \"homogeneous block\"\n[sph]\ndx = 1e-5\n[sph.time]\nend = " + testing::number(end) +
      "\ncheck_interval = 5\n"
      "[sph.domain]\nmin = [-4e-4, -4e-4]\nmax = [4e-4, 4e-4]\n"
      "[sph.material]\n[sph.mechanics]\n";
  if (plastic) text += "[sph.plasticity]\ntaylor_quinney = 0.9\n";
  const std::string a = testing::number(half_side), b = testing::number(driven_from);
  text += "[[sph.body]]\nshape = \"rectangle\"\nmin = [-" + a + ", -" + a + "]\nmax = [" + a +
          ", " + a + "]\nvelocity_gradient = " + gradient +
          "\n[[sph.boundary]]\nvelocity_kind = \"prescribed\"\nvelocity_gradient = " + gradient +
          "\n[sph.boundary.region]\nmin = [-" + b + ", -" + b + "]\nmax = [" + b + ", " + b +
          "]\noutside = true\n";
  return text;
}

struct Averages {
  double sxx = 0, syy = 0, sxy = 0, szz = 0, pressure = 0, von_mises = 0, plastic_strain = 0,
         temperature = 0;
};

// Averages over the particles within 4 dx of the centre (initially).
Averages centre_average(const HostParticles& p) {
  Averages a;
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (std::hypot(p.x[i], p.y[i]) > 4.5 * dx) continue;
    a.sxx += p.stress_xx(i);
    a.syy += p.stress_yy(i);
    a.sxy += p.sxy[i];
    a.szz += p.stress_zz(i);
    a.pressure += p.pressure[i];
    a.von_mises += p.von_mises(i);
    a.plastic_strain += p.plastic_strain[i];
    a.temperature += p.temperature[i];
    ++n;
  }
  EXPECT_GT(n, 20);
  for (double* v : {&a.sxx, &a.syy, &a.sxy, &a.szz, &a.pressure, &a.von_mises, &a.plastic_strain,
                    &a.temperature})
    *v /= n;
  return a;
}

TEST(HomogeneousBlock, ElasticStressFollowsHookesLawInPlaneStrain) {
  // Uniaxial strain in y (vy = -rate y): sigma_yy = -(lambda + 2G) e, sigma_xx = sigma_zz =
  // -lambda e with e = 1 - exp(-rate t) the engineering strain (small here: 1e-3).
  const double rate = 2e4, end = 5e-8;
  const Config config = testing::config_from(scene("[0, 0, 0, -2e4]", end, false));
  Solver<double> solver(config, Backend::cpu());
  solver.advance_to(end);
  const Averages a = centre_average(solver.to_host());
  const double e = 1 - std::exp(-rate * end);
  const double g = config.material.shear_modulus(), k = config.material.bulk_modulus();
  const double lambda = k - 2 * g / 3;
  EXPECT_NEAR(a.syy / (-(lambda + 2 * g) * e), 1.0, 0.02) << "sigma_yy = " << a.syy;
  EXPECT_NEAR(a.sxx / (-lambda * e), 1.0, 0.02) << "sigma_xx = " << a.sxx;
  EXPECT_NEAR(a.szz / (-lambda * e), 1.0, 0.02) << "sigma_zz = " << a.szz;
  EXPECT_NEAR(a.sxy, 0.0, 1e-6 * lambda * e);
  std::printf("uniaxial strain %.3e: sigma_yy %.5e Pa (Hooke %.5e), sigma_xx %.5e (Hooke %.5e)\n",
              e, a.syy, -(lambda + 2 * g) * e, a.sxx, -lambda * e);
}

// The same material point integrated on its own: proportional isochoric loading at equivalent
// strain rate e_dot, q' = 3G (e_dot - ep'), q = sigma_y(ep, ep', T) once yielding, adiabatic
// heating T' = chi q ep' / (rho cp); 20000 implicit substeps, the return solved by bisection.
struct MaterialPoint {
  double von_mises = 0, plastic_strain = 0, temperature = 300;
};

MaterialPoint integrate_material_point(const Config& c, double equivalent_rate, double end) {
  const JohnsonCook& jc = c.johnson_cook;
  const double g3 = 3 * c.material.shear_modulus();
  const int steps = 20000;
  const double dt = end / steps;
  MaterialPoint m;
  for (int k = 0; k < steps; ++k) {
    const double trial = m.von_mises + g3 * equivalent_rate * dt;
    if (trial <= flow_stress(jc, m.plastic_strain, 0, m.temperature)) {
      m.von_mises = trial;
      continue;
    }
    double lo = 0, hi = trial / g3;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      const double f =
          trial - g3 * mid - flow_stress(jc, m.plastic_strain + mid, mid / dt, m.temperature);
      (f > 0 ? lo : hi) = mid;
    }
    const double increment = 0.5 * (lo + hi);
    m.von_mises = trial - g3 * increment;
    m.plastic_strain += increment;
    m.temperature += c.taylor_quinney * m.von_mises * increment /
                     (c.material.density * c.material.specific_heat);
  }
  return m;
}

class PlasticBlock : public ::testing::TestWithParam<const char*> {};

TEST_P(PlasticBlock, FlowStressAndTemperatureFollowJohnsonCook) {
  // Isochoric plane strain D = diag(r, -r) (or its 45-degree rotation, all shear: Sxy counted
  // twice in S:S), equivalent strain rate 2 r / sqrt(3), to an equivalent strain of 0.17.
  const double rate = 2e5, end = 7.5e-7;
  const Config config = testing::config_from(scene(GetParam(), end, true));
  Solver<double> solver(config, Backend::cpu());
  solver.advance_to(end);
  const Averages a = centre_average(solver.to_host());
  const MaterialPoint ref = integrate_material_point(config, 2 * rate / std::sqrt(3.0), end);
  const double t0 = 300;
  std::printf(
      "%s: von Mises %.5e Pa (reference %.5e), plastic strain %.5f (%.5f), "
      "T %.3f K (%.3f), pressure %.3e Pa\n",
      GetParam(), a.von_mises, ref.von_mises, a.plastic_strain, ref.plastic_strain, a.temperature,
      ref.temperature, a.pressure);
  EXPECT_NEAR(a.von_mises / ref.von_mises, 1.0, 0.02);
  EXPECT_NEAR((a.temperature - t0) / (ref.temperature - t0), 1.0, 0.02);
  EXPECT_NEAR(a.plastic_strain / ref.plastic_strain, 1.0, 0.02);
  // The volume is kept (isochoric): the uncorrected SPH divergence on the stretched lattice
  // drifts by about 1.5% of the applied strain, i.e. a density error of about 0.2% (a pressure
  // of a fifth of the flow stress, as K / sigma_y is about 140), which we bound.
  EXPECT_LT(std::abs(a.pressure) / config.material.bulk_modulus(), 0.004);
  // The stress is on the Johnson-Cook surface of the reference state at the applied rate.
  const double curve = flow_stress(config.johnson_cook, ref.plastic_strain,
                                   2 * rate / std::sqrt(3.0), ref.temperature);
  EXPECT_NEAR(a.von_mises / curve, 1.0, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Orientations, PlasticBlock,
                         ::testing::Values("[2e5, 0, 0, -2e5]", "[0, 2e5, 2e5, 0]"),
                         [](const auto& info) {
                           return std::string(info.index == 0 ? "Axes" : "Rotated45");
                         });

}  // namespace
}  // namespace cosim::sph
