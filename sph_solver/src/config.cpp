// Reads and checks the [sph] table of a scene into cosim::sph::Config.
#include "cosim/sph/config.hpp"

#include <algorithm>
#include <cmath>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::sph {

double Material::sound_speed() const { return std::sqrt(bulk_modulus() / density); }

const std::vector<std::string>& probe_fields() {
  static const std::vector<std::string> fields = {
      "temperature", "pressure",   "stress_xx",  "stress_yy",  "stress_xy",
      "stress_zz",   "von_mises",  "velocity_x", "velocity_y", "plastic_strain",
      "position_x",  "position_y", "density"};
  return fields;
}

namespace {

std::array<double, 2> pair(const SceneSection& s, std::string_view key, std::string_view unit,
                           Range range = Range::any()) {
  const auto v = s.numbers(key, unit, range, 2);
  return {v[0], v[1]};
}

Region read_region(const SceneSection& s) {
  Region r;
  r.min = pair(s, "min", "m");
  r.max = pair(s, "max", "m");
  r.outside = s.boolean("outside", false);
  if (r.min[0] > r.max[0] || r.min[1] > r.max[1]) s.fail("max", "region max is below its min");
  return r;
}

Body read_body(const SceneSection& s) {
  Body b;
  b.shape = s.choice("shape", {"rectangle", "ring"});
  if (b.shape == "rectangle") {
    b.min = pair(s, "min", "m");
    b.max = pair(s, "max", "m");
    if (b.min[0] > b.max[0] || b.min[1] > b.max[1]) s.fail("max", "rectangle max is below min");
  } else {
    b.center = pair(s, "center", "m");
    b.inner_radius = s.number("inner_radius", "m", Range::non_negative());
    b.outer_radius = s.number("outer_radius", "m", Range::positive());
    if (b.outer_radius <= b.inner_radius)
      s.fail("outer_radius", "ring outer_radius must exceed inner_radius");
  }
  if (s.has("velocity")) b.velocity = pair(s, "velocity", "m/s");
  if (s.has("velocity_gradient")) {
    const auto g = s.numbers("velocity_gradient", "1/s", Range::any(), 4);
    b.velocity_gradient = {g[0], g[1], g[2], g[3]};
  }
  b.temperature = s.number("temperature", "K", Range::positive(), 300);
  return b;
}

// A body must lie inside [sph.domain] (the neighbour grid's extent): a particle placed outside
// it would fail, or be removed, at the first step.
void check_body_inside_domain(const SceneSection& s, const Body& b, const Domain& domain) {
  const bool ring = b.shape == "ring";
  const std::array<double, 2> lo =
      ring ? std::array<double, 2>{b.center[0] - b.outer_radius, b.center[1] - b.outer_radius}
           : b.min;
  const std::array<double, 2> hi =
      ring ? std::array<double, 2>{b.center[0] + b.outer_radius, b.center[1] + b.outer_radius}
           : b.max;
  for (int axis = 0; axis < 2; ++axis)
    if (lo[axis] < domain.min[axis] || hi[axis] > domain.max[axis])
      s.fail(ring ? "center" : (lo[axis] < domain.min[axis] ? "min" : "max"),
             std::string("the body reaches ") + (axis == 0 ? "x" : "y") + " = " +
                 with_unit(lo[axis] < domain.min[axis] ? lo[axis] : hi[axis], "m") +
                 ", outside sph.domain (" + with_unit(domain.min[axis], "m") + " .. " +
                 with_unit(domain.max[axis], "m") + "): widen [sph.domain] or move the body");
}

Boundary read_boundary(const SceneSection& s) {
  Boundary b;
  b.region = read_region(s.section("region"));
  const std::string kind = s.choice("velocity_kind", {"free", "fixed", "prescribed"}, "free");
  if (kind == "fixed") b.prescribe_velocity = true;
  if (kind == "prescribed") {
    b.prescribe_velocity = true;
    if (s.has("velocity")) b.velocity = pair(s, "velocity", "m/s");
    if (s.has("velocity_gradient")) {
      const auto g = s.numbers("velocity_gradient", "1/s", Range::any(), 4);
      b.velocity_gradient = {g[0], g[1], g[2], g[3]};
    }
  }
  if (s.has("temperature")) b.temperature = s.number("temperature", "K", Range::positive());
  if (!b.prescribe_velocity && !b.temperature)
    s.fail("velocity_kind", "a boundary must prescribe the velocity or hold a temperature");
  return b;
}

}  // namespace

std::shared_ptr<const Config> share_config(const Config& config) {
  return std::make_shared<const Config>(config);
}

double stable_time_step(const Config& c, double max_speed) {
  double dt = c.numerics.max_dt;
  if (c.modules.mechanics) {
    dt = std::min(dt,
                  c.numerics.cfl * c.smoothing_length() / (c.material.sound_speed() + max_speed));
    // No particle may cross half the neighbour-list skin within one step (with margin 2).
    if (max_speed > 0) dt = std::min(dt, 0.25 * c.numerics.skin_over_dx * c.dx / max_speed);
  }
  if (c.modules.heat_conduction)
    dt = std::min(dt, c.numerics.thermal_safety * 0.25 * c.dx * c.dx * c.material.density *
                          c.material.specific_heat / c.material.conductivity);
  return dt;
}

Config read_config(const SceneSection& root) {
  Config c;
  c.name = root.string("name", "unnamed");
  const SceneSection s = root.section("sph");
  c.precision = s.choice("precision", {"double", "float"}, "double");
  c.dx = s.number("dx", "m", Range::positive());
  c.h_over_dx = s.number("h_over_dx", "-", Range::closed(1.0, 3.0), c.h_over_dx);
  c.initial_temperature = s.number("reference_temperature", "K", Range::positive(), 300);

  const SceneSection time = s.section("time");
  c.end_time = time.number("end", "s", Range::positive());
  c.max_steps = time.integer("max_steps", 1, std::int64_t(1) << 40, c.max_steps);
  c.numerics.cfl = time.number("cfl", "-", {0.0, 1.0, false, true}, c.numerics.cfl);
  c.numerics.thermal_safety =
      time.number("thermal_safety", "-", {0.0, 1.0, false, true}, c.numerics.thermal_safety);
  c.numerics.max_dt = time.number("max_dt", "s", Range::positive(), c.numerics.max_dt);
  c.numerics.dt_interval = int(time.integer("check_interval", 1, 1000, c.numerics.dt_interval));

  const SceneSection neighbours = s.section("domain");
  c.domain.min = pair(neighbours, "min", "m");
  c.domain.max = pair(neighbours, "max", "m");
  if (c.domain.min[0] >= c.domain.max[0] || c.domain.min[1] >= c.domain.max[1])
    neighbours.fail("max", "domain max must exceed min");
  c.domain.remove_leaving =
      neighbours.choice("on_leaving", {"error", "remove"}, "error") == "remove";
  c.numerics.skin_over_dx =
      neighbours.number("skin_over_dx", "-", Range::closed(0.01, 2.0), c.numerics.skin_over_dx);

  const SceneSection mat = s.section("material");
  c.material.density = mat.number("density", "kg/m3", Range::positive(), c.material.density);
  c.material.youngs_modulus =
      mat.number("youngs_modulus", "Pa", Range::positive(), c.material.youngs_modulus);
  c.material.poisson_ratio =
      mat.number("poisson_ratio", "-", {-1.0, 0.5, false, false}, c.material.poisson_ratio);
  c.material.specific_heat =
      mat.number("specific_heat", "J/(kg K)", Range::positive(), c.material.specific_heat);
  c.material.conductivity =
      mat.number("conductivity", "W/(m K)", Range::non_negative(), c.material.conductivity);

  Modules& m = c.modules;
  if (auto mech = s.optional_section("mechanics")) {
    m.mechanics = true;
    m.deviatoric_stress = mech->boolean("deviatoric_stress", true);
    if (mech->has("body_force")) {
      c.body_force = pair(*mech, "body_force", "m/s2");
      m.body_force = c.body_force[0] != 0 || c.body_force[1] != 0;
    }
  }
  if (auto jc = s.optional_section("plasticity")) {
    if (!m.deviatoric_stress)
      jc->fail("", "plasticity needs [sph.mechanics] with deviatoric_stress");
    m.plasticity = true;
    JohnsonCook& j = c.johnson_cook;
    j.A = jc->number("A", "Pa", Range::positive(), j.A);
    j.B = jc->number("B", "Pa", Range::non_negative(), j.B);
    j.C = jc->number("C", "-", Range::non_negative(), j.C);
    j.m = jc->number("m", "-", Range::positive(), j.m);
    j.n = jc->number("n", "-", Range::positive(), j.n);
    j.reference_temperature =
        jc->number("reference_temperature", "K", Range::positive(), j.reference_temperature);
    j.melting_temperature =
        jc->number("melting_temperature", "K", Range::positive(), j.melting_temperature);
    if (j.melting_temperature <= j.reference_temperature)
      jc->fail("melting_temperature", "must exceed reference_temperature");
    j.reference_strain_rate =
        jc->number("reference_strain_rate", "1/s", Range::positive(), j.reference_strain_rate);
    if (jc->has("taylor_quinney")) {
      c.taylor_quinney = jc->number("taylor_quinney", "-", Range::closed(0, 1));
      m.plastic_heat = c.taylor_quinney > 0;
    }
  }
  if (auto heat = s.optional_section("heat_conduction")) {
    m.heat_conduction = heat->boolean("enabled", true);
    if (m.heat_conduction && c.material.conductivity <= 0)
      heat->fail("enabled", "heat conduction needs material.conductivity > 0");
  }
  if (auto av = s.optional_section("artificial_viscosity")) {
    if (!m.mechanics) av->fail("", "artificial viscosity needs [sph.mechanics]");
    m.artificial_viscosity = true;
    c.viscosity_alpha = av->number("alpha", "-", Range::non_negative(), 1.0);
    c.viscosity_beta = av->number("beta", "-", Range::non_negative(), 1.0);
  }
  if (auto as = s.optional_section("artificial_stress")) {
    if (!m.mechanics) as->fail("", "artificial stress needs [sph.mechanics]");
    m.artificial_stress = as->boolean("enabled", true);
    c.artificial_stress_epsilon = as->number("epsilon", "-", Range::non_negative(), 0.3);
    c.artificial_stress_exponent = int(as->integer("exponent", 1, 8, 4));
  }
  if (auto xs = s.optional_section("xsph")) {
    if (!m.mechanics) xs->fail("", "XSPH needs [sph.mechanics]");
    m.xsph = true;
    c.xsph_epsilon = xs->number("epsilon", "-", Range::closed(0, 1), 0.5);
    c.xsph_velocity_filter = xs->number("velocity_filter", "-", Range::closed(0, 0.5), 0.0);
  }

  for (const auto& b : s.sections("body")) {
    c.bodies.push_back(read_body(b));
    check_body_inside_domain(b, c.bodies.back(), c.domain);
  }
  if (c.bodies.empty()) s.fail("body", "the scene has no [[sph.body]]");
  c.max_particles = s.integer("max_particles", 1, std::int64_t(1) << 31, c.max_particles);
  if (const double count = body_particle_count(c); count > double(c.max_particles))
    s.fail("dx", with_unit(c.dx, "m") + " makes " + count_text(count) +
                     " particles of the bodies, more than sph.max_particles = " +
                     count_text(double(c.max_particles)) +
                     " (about 1.6 kB each on the device): a coarser dx, or raise max_particles");
  for (const auto& b : s.sections("boundary")) c.boundaries.push_back(read_boundary(b));
  for (const auto& p : s.sections("probe")) {
    Probe probe;
    probe.name = p.string("name");
    probe.position = pair(p, "position", "m");
    probe.field = p.choice("field", probe_fields());
    c.probes.push_back(probe);
  }
  if (auto out = s.optional_section("output")) {
    c.output.interval = out->number("interval", "s", Range::non_negative(), 0);
    c.output.frame_interval = out->number("frame_interval", "s", Range::non_negative(), 0);
  }
  return c;
}

void check_run_length(const Config& c, const SceneSection& root) {
  const double largest_step = stable_time_step(c, 0.0);
  if (const double steps = c.end_time / largest_step; steps > double(c.max_steps))
    root.section("sph").section("time").fail(
        "end", with_unit(c.end_time, "s") + " takes at least " + count_text(steps) +
                   " steps of at most " + with_unit(largest_step, "s") +
                   ", more than sph.time.max_steps = " + count_text(double(c.max_steps)));
}

}  // namespace cosim::sph
