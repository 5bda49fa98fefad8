// Reads and checks the [sph] table of a scene into cosim::sph::Config.
#include "cosim/sph/config.hpp"

#include <algorithm>
#include <cmath>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"
#include "cosim/coupling/coupling_keys.hpp"
#include "cosim/coupling/sph_keys.hpp"

namespace cosim::sph {

double Material::sound_speed() const { return std::sqrt(bulk_modulus() / density); }

const std::vector<std::string>& probe_fields() {
  static const std::vector<std::string> fields = keys::sph::probe_keys::field.words();
  return fields;
}

namespace {

namespace k = keys::sph;

std::array<double, 2> pair(const SceneSection& s, const keys::NumbersKey& key) {
  const auto v = s.numbers(key);
  return {v[0], v[1]};
}

std::array<double, 4> gradient(const SceneSection& s, const keys::NumbersKey& key) {
  const auto g = s.numbers(key);
  return {g[0], g[1], g[2], g[3]};
}

Region read_region(const SceneSection& s) {
  namespace b = k::boundary_keys;
  Region r;
  r.min = pair(s, b::region_min);
  r.max = pair(s, b::region_max);
  r.outside = s.boolean(b::region_outside);
  if (r.min[0] > r.max[0] || r.min[1] > r.max[1]) s.fail("max", "region max is below its min");
  return r;
}

Body read_body(const SceneSection& s) {
  namespace b = k::body_keys;
  Body body;
  body.shape = s.choice(b::shape);
  if (body.shape == "rectangle") {
    body.min = pair(s, b::min);
    body.max = pair(s, b::max);
    if (body.min[0] > body.max[0] || body.min[1] > body.max[1])
      s.fail("max", "rectangle max is below min");
  } else {
    body.center = pair(s, b::center);
    body.inner_radius = s.number(b::inner_radius);
    body.outer_radius = s.number(b::outer_radius);
    if (body.outer_radius <= body.inner_radius)
      s.fail("outer_radius", "ring outer_radius must exceed inner_radius");
  }
  if (s.has(b::velocity)) body.velocity = pair(s, b::velocity);
  if (s.has(b::velocity_gradient)) body.velocity_gradient = gradient(s, b::velocity_gradient);
  body.temperature = s.number(b::temperature);
  return body;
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
  namespace k_b = k::boundary_keys;
  Boundary b;
  b.region = read_region(s.section(k_b::region));
  const std::string kind = s.choice(k_b::velocity_kind);
  if (kind == "fixed") b.prescribe_velocity = true;
  if (kind == "prescribed") {
    b.prescribe_velocity = true;
    if (s.has(k_b::velocity)) b.velocity = pair(s, k_b::velocity);
    if (s.has(k_b::velocity_gradient)) b.velocity_gradient = gradient(s, k_b::velocity_gradient);
  }
  if (s.has(k_b::temperature)) b.temperature = s.number(k_b::temperature);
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
  c.name = root.string(keys::scene::name);
  const SceneSection s = root.section(k::table);
  c.precision = s.choice(k::precision);
  c.dx = s.number(k::dx);
  c.h_over_dx = s.number(k::h_over_dx);
  c.initial_temperature = s.number(k::reference_temperature);

  const SceneSection time = s.section(k::time::table);
  c.end_time = time.number(k::time::end);
  c.max_steps = time.integer(k::time::max_steps);
  c.numerics.cfl = time.number(k::time::cfl);
  c.numerics.thermal_safety = time.number(k::time::thermal_safety);
  c.numerics.max_dt = time.number(k::time::max_dt);
  c.numerics.dt_interval = int(time.integer(k::time::check_interval));

  const SceneSection neighbours = s.section(k::domain::table);
  c.domain.min = pair(neighbours, k::domain::min);
  c.domain.max = pair(neighbours, k::domain::max);
  if (c.domain.min[0] >= c.domain.max[0] || c.domain.min[1] >= c.domain.max[1])
    neighbours.fail("max", "domain max must exceed min");
  c.domain.remove_leaving = neighbours.choice(k::domain::on_leaving) == "remove";
  c.numerics.skin_over_dx = neighbours.number(k::domain::skin_over_dx);

  const SceneSection mat = s.section(k::material::table);
  c.material.density = mat.number(k::material::density);
  c.material.youngs_modulus = mat.number(k::material::youngs_modulus);
  c.material.poisson_ratio = mat.number(k::material::poisson_ratio);
  c.material.specific_heat = mat.number(k::material::specific_heat);
  c.material.conductivity = mat.number(k::material::conductivity);

  Modules& m = c.modules;
  if (auto mech = s.optional_section(k::mechanics::table)) {
    m.mechanics = true;
    m.deviatoric_stress = mech->boolean(k::mechanics::deviatoric_stress);
    if (mech->has(k::mechanics::body_force)) {
      c.body_force = pair(*mech, k::mechanics::body_force);
      m.body_force = c.body_force[0] != 0 || c.body_force[1] != 0;
    }
  }
  if (auto jc = s.optional_section(k::plasticity::table)) {
    namespace p = k::plasticity;
    if (!m.deviatoric_stress)
      jc->fail("", "plasticity needs [sph.mechanics] with deviatoric_stress");
    m.plasticity = true;
    JohnsonCook& j = c.johnson_cook;
    j.A = jc->number(p::A);
    j.B = jc->number(p::B);
    j.C = jc->number(p::C);
    j.m = jc->number(p::m);
    j.n = jc->number(p::n);
    j.reference_temperature = jc->number(p::reference_temperature);
    j.melting_temperature = jc->number(p::melting_temperature);
    if (j.melting_temperature <= j.reference_temperature)
      jc->fail("melting_temperature", "must exceed reference_temperature");
    j.reference_strain_rate = jc->number(p::reference_strain_rate);
    if (jc->has(p::taylor_quinney)) {
      c.taylor_quinney = jc->number(p::taylor_quinney);
      m.plastic_heat = c.taylor_quinney > 0;
    }
  }
  if (auto heat = s.optional_section(k::heat_conduction::table)) {
    m.heat_conduction = heat->boolean(k::heat_conduction::enabled);
    if (m.heat_conduction && c.material.conductivity <= 0)
      heat->fail("enabled", "heat conduction needs material.conductivity > 0");
  }
  if (auto av = s.optional_section(k::artificial_viscosity::table)) {
    if (!m.mechanics) av->fail("", "artificial viscosity needs [sph.mechanics]");
    m.artificial_viscosity = true;
    c.viscosity_alpha = av->number(k::artificial_viscosity::alpha);
    c.viscosity_beta = av->number(k::artificial_viscosity::beta);
  }
  if (auto as = s.optional_section(k::artificial_stress::table)) {
    if (!m.mechanics) as->fail("", "artificial stress needs [sph.mechanics]");
    m.artificial_stress = as->boolean(k::artificial_stress::enabled);
    c.artificial_stress_epsilon = as->number(k::artificial_stress::epsilon);
    c.artificial_stress_exponent = int(as->integer(k::artificial_stress::exponent));
  }
  if (auto xs = s.optional_section(k::xsph::table)) {
    if (!m.mechanics) xs->fail("", "XSPH needs [sph.mechanics]");
    m.xsph = true;
    c.xsph_epsilon = xs->number(k::xsph::epsilon);
    c.xsph_velocity_filter = xs->number(k::xsph::velocity_filter);
  }

  for (const auto& b : s.sections(k::body)) {
    c.bodies.push_back(read_body(b));
    check_body_inside_domain(b, c.bodies.back(), c.domain);
  }
  if (c.bodies.empty()) s.fail("body", "the scene has no [[sph.body]]");
  c.max_particles = s.integer(k::max_particles);
  if (const double count = body_particle_count(c); count > double(c.max_particles))
    s.fail("dx", with_unit(c.dx, "m") + " makes " + count_text(count) +
                     " particles of the bodies, more than sph.max_particles = " +
                     count_text(double(c.max_particles)) +
                     " (about 1.6 kB each on the device): a coarser dx, or raise max_particles");
  for (const auto& b : s.sections(k::boundary)) c.boundaries.push_back(read_boundary(b));
  for (const auto& p : s.sections(k::probe)) {
    Probe probe;
    probe.name = p.string(k::probe_keys::name);
    probe.position = pair(p, k::probe_keys::position);
    probe.field = p.choice(k::probe_keys::field);
    c.probes.push_back(probe);
  }
  if (auto out = s.optional_section(k::output::table)) {
    c.output.interval = out->number(k::output::interval);
    c.output.frame_interval = out->number(k::output::frame_interval);
  }
  return c;
}

void check_run_length(const Config& c, const SceneSection& root) {
  const double largest_step = stable_time_step(c, 0.0);
  if (const double steps = c.end_time / largest_step; steps > double(c.max_steps))
    root.section(k::table)
        .section(k::time::table)
        .fail("end", with_unit(c.end_time, "s") + " takes at least " + count_text(steps) +
                         " steps of at most " + with_unit(largest_step, "s") +
                         ", more than sph.time.max_steps = " + count_text(double(c.max_steps)));
}

}  // namespace cosim::sph
