// SPH step benchmark: time per step of the full thermo-mechanical workpiece (plasticity, plastic
// heat, conduction, viscosity, artificial stress, XSPH) for 6k, 150k, 600k and 2.4M particles in
// double and float, with the effective memory bandwidth, the neighbour-search share and, for the
// same scene, the CPU time.
//
//   bench_sph [--backend cuda|cpu|auto] [--particles 6000,150000,600000,2400000]
//             [--precision double,float] [--steps 500] [--cpu-steps 5] [--cpu-max 600000]
//             [--check-interval 10] [--lanes 0,1,8,32]  (lanes per particle; 0: automatic)
//             [--variant lean,reference]  (numerics.loop_variant, docs/sph.md)
//             [--near-lists on|off]  [--skin 0.3,0.15]  (Verlet skin / dx)
//             [--near-margin 0.5]  (near margin / skin)
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cosim/core/app.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/command_line.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/sph/particles.hpp"
#include "cosim/sph/solver.hpp"

namespace {

using namespace cosim;
using namespace cosim::sph;

// A square Ti6Al4V block of about n particles at the paper's 2.01 um spacing, sheared like a
// workpiece under a tool (v = vc y / H, vc = 4 m/s), bottom row fixed at 300 K.
int check_interval = 10;  // --check-interval: steps between host checks (dt, list, failures)
int lanes = 0;            // --lanes: GPU threads per particle in the neighbour loops (0: auto)
std::string variant = Numerics{}.loop_variant;  // --variant: numerics.loop_variant
double skin_over_dx = 0.3;                      // --skin: the Verlet skin / dx
double near_margin = 0.5;                       // --near-margin: the near lists' margin / skin
bool near_lists = true;                         // --near-lists: numerics.near_lists

Config block_scene(std::size_t n, const std::string& precision) {
  Config c;
  c.numerics.dt_interval = check_interval;
  c.numerics.lanes_per_particle = lanes;
  c.numerics.loop_variant = variant;
  c.numerics.skin_over_dx = skin_over_dx;
  c.numerics.near_margin_over_skin = near_margin;
  c.numerics.near_lists = near_lists;
  c.name = "bench block";
  c.precision = precision;
  c.dx = 2.01e-6;
  const long side = std::lround(std::sqrt(double(n)));
  const double length = double(side - 1) * c.dx;
  c.end_time = 1;
  Modules& m = c.modules;
  m.mechanics = m.deviatoric_stress = m.plasticity = m.plastic_heat = m.heat_conduction = true;
  m.artificial_viscosity = m.artificial_stress = m.xsph = true;
  c.domain.min = {-0.2 * length - 10 * c.dx, -0.2 * length - 10 * c.dx};
  c.domain.max = {1.2 * length + 10 * c.dx, 1.2 * length + 10 * c.dx};
  Body body;
  body.shape = "rectangle";
  body.min = {0, 0};
  body.max = {length, length};
  body.velocity_gradient = {0, 4.0 / length, 0, 0};
  c.bodies.push_back(body);
  Boundary bottom;
  bottom.region.min = {-1, -1};
  bottom.region.max = {1, 0.5 * c.dx};
  bottom.prescribe_velocity = true;
  bottom.temperature = 300;
  c.boundaries.push_back(bottom);
  return c;
}

struct Result {
  double seconds_per_step = 0, neighbour_share = 0, bytes_per_step = 0, pairs_per_particle = 0;
  double near_pairs_per_particle = 0;  // entries the loops walk with near lists (0: off)
  std::int64_t builds = 0, near_refreshes = 0, near_fallbacks = 0;  // in the timed steps
  std::size_t particles = 0;
  unsigned lanes = 1;
};

// Compulsory traffic of one step (each array once per kernel, neighbours' records counted once):
// loop A reads packed_a, the list and the stress/plastic/thermal state, writes the state and
// packed_b; loop B reads packed_b and the list, writes velocities, accelerations, temperature and
// packed_a. Real-sized words per particle: A 16 + 2 (x_ref) + 8 (S r/w) + 4 (epsp, wp r/w)
// + 2 (T) + 3 (x, y, rho) + 2 (speed, displacement) + 16; B 16 + 5 + 16. Plus 2 x (4-byte
// offset + 4 bytes per pair) and 2 flag bytes.
double bytes_per_step(std::size_t n, std::size_t pairs, std::size_t real_size) {
  const double words = 16 + 2 + 8 + 4 + 2 + 3 + 2 + 16 + 16 + 5 + 16;
  return double(n) * (words * double(real_size) + 8 + 3) + 8.0 * double(pairs);
}

template <class Real>
Result measure(std::size_t n, const Backend& backend, int steps) {
  Solver<Real> solver(block_scene(n, sizeof(Real) == 8 ? "double" : "float"), backend);
  for (int k = 0; k < 20; ++k) solver.step();  // initial build, first checks
  backend.synchronize();
  const double neighbour_before = solver.statistics().neighbour_seconds;
  const std::int64_t builds_before = solver.statistics().neighbour_builds;
  const std::int64_t refreshes_before = solver.statistics().near_refreshes;
  const std::int64_t fallbacks_before = solver.statistics().near_fallbacks;
  const auto begin = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) solver.step();
  backend.synchronize();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  Result r;
  r.particles = solver.particle_count();
  r.lanes = solver.statistics().lanes_per_particle;
  r.seconds_per_step = seconds / steps;
  // Builds in the timed steps (rare at this speed), plus one build amortised over the skin's
  // lifetime would be fairer; we report the measured share and time one build separately.
  r.neighbour_share = (solver.statistics().neighbour_seconds - neighbour_before) / seconds;
  r.pairs_per_particle = double(solver.statistics().neighbour_pairs) / double(r.particles);
  r.near_pairs_per_particle = double(solver.statistics().near_pairs) / double(r.particles);
  r.builds = solver.statistics().neighbour_builds - builds_before;
  r.near_refreshes = solver.statistics().near_refreshes - refreshes_before;
  r.near_fallbacks = solver.statistics().near_fallbacks - fallbacks_before;
  r.bytes_per_step = bytes_per_step(r.particles, solver.statistics().neighbour_pairs, sizeof(Real));
  return r;
}

// The time of one neighbour-list build (sort, reorder, list) at n particles, by forcing builds.
template <class Real>
double build_seconds(std::size_t n, const Backend& backend) {
  Config c = block_scene(n, sizeof(Real) == 8 ? "double" : "float");
  c.numerics.skin_over_dx = 0.01;  // the list expires at once: a build at every check
  c.numerics.dt_interval = 1;
  Solver<Real> solver(c, backend);
  for (int k = 0; k < 5; ++k) solver.step();
  const auto& st = solver.statistics();
  const double before = st.neighbour_seconds;
  const std::int64_t builds_before = st.neighbour_builds;
  for (int k = 0; k < 20; ++k) solver.step();
  const std::int64_t builds = st.neighbour_builds - builds_before;
  return builds > 0 ? (st.neighbour_seconds - before) / double(builds) : 0.0;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) parts.push_back(item);
  return parts;
}

template <class Real>
void run_case(std::size_t n, const Backend& backend, int steps, int cpu_steps, std::size_t cpu_max,
              const char* precision) {
  const Result r = measure<Real>(n, backend, steps);
  const double build = build_seconds<Real>(n, backend);
  std::printf(
      "%9zu  %-6s  %-8s  %10.2f us/step  %8.1f GB/s  neighbour share %5.1f%% "
      "(one build %8.1f us)  %5.1f pairs/particle  %2u lanes  skin %.2f dx  %s",
      r.particles, precision, backend.is_cuda() ? "cuda" : "cpu", r.seconds_per_step * 1e6,
      r.bytes_per_step / r.seconds_per_step / 1e9, 100 * r.neighbour_share, build * 1e6,
      r.pairs_per_particle, r.lanes, skin_over_dx, variant.c_str());
  if (!near_lists) std::printf(" (full Verlet list)");
  if (r.near_pairs_per_particle > 0)
    std::printf(" (%.1f near pairs/particle, %lld refreshes, %lld fallbacks)",
                r.near_pairs_per_particle, static_cast<long long>(r.near_refreshes),
                static_cast<long long>(r.near_fallbacks));
  std::printf("  %lld builds", static_cast<long long>(r.builds));
  if (backend.is_cuda() && cpu_steps > 0 && n <= cpu_max) {
    const Result cpu = measure<Real>(n, Backend::cpu(), cpu_steps);
    std::printf("  | CPU %10.2f us/step (%.1fx)", cpu.seconds_per_step * 1e6,
                cpu.seconds_per_step / r.seconds_per_step);
  }
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  return cosim::run_guarded("bench_sph", [&]() -> int {
    CLI::App app{"bench_sph: time per step of the SPH workpiece solver"};
    std::string backend_request = "auto", particle_list = "6000,150000,600000,2400000",
                precisions = "double,float", lane_list = "0", variant_list = variant,
                skin_list = "0.3";
    int steps = 500, cpu_steps = 5;
    std::size_t cpu_max = 600000;
    app.add_option("--backend", backend_request, "cpu, cuda or auto");
    int device = 0;
    cosim::add_device_options(app, device);
    app.add_option("--particles", particle_list, "comma-separated particle counts");
    app.add_option("--precision", precisions, "double, float or both (comma-separated)");
    app.add_option("--steps", steps, "timed steps per case");
    app.add_option("--cpu-steps", cpu_steps, "timed CPU steps for the same scene (0: none)");
    app.add_option("--cpu-max", cpu_max, "largest particle count also timed on the CPU");
    app.add_option("--check-interval", check_interval,
                   "steps between host checks (scene key sph.time.check_interval)");
    app.add_option("--lanes", lane_list,
                   "GPU threads per particle in the neighbour loops, comma-separated (0: auto)");
    app.add_option("--variant", variant_list,
                   "neighbour-loop variants, comma-separated: lean (the default), reference "
                   "(docs/sph.md)");
    std::string near_switch = "on";
    app.add_option("--near-lists", near_switch,
                   "on: the loops walk the near lists (the default); off: the whole Verlet list")
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option("--skin", skin_list, "Verlet skin / dx, comma-separated (default 0.3)");
    app.add_option("--near-margin", near_margin, "near lists' margin / skin (with --near-lists on)")
        ->check(CLI::Range(0.01, 1.0));
    if (const auto stop = cosim::parse_command_line(app, argc, argv)) return *stop;
    near_lists = near_switch == "on";
    cosim::setup_logging("bench_sph", "warn");
    const cosim::Backend backend = cosim::select_backend(backend_request, device);
    std::printf(
        "bench_sph on %s; full thermo-mechanics, dx = 2.01 um, h = 1.5 dx, "
        "check every %d steps\n",
        backend.description().c_str(), check_interval);
    for (const std::string& count : split(particle_list)) {
      const std::size_t n = std::stoul(count);
      for (const std::string& skin : split(skin_list))
        for (const std::string& variant_name : split(variant_list))
          for (const std::string& lane_count : split(lane_list))
            for (const std::string& precision : split(precisions)) {
              try {
                lanes = std::stoi(lane_count);
                skin_over_dx = std::stod(skin);
              } catch (const std::exception&) {
                throw cosim::InputError("--lanes, --skin: comma-separated numbers, not " +
                                        lane_count + " / " + skin);
              }
              variant = variant_name;
              if (precision == "double")
                run_case<double>(n, backend, steps, cpu_steps, cpu_max, "double");
              else if (precision == "float")
                run_case<float>(n, backend, steps, cpu_steps, cpu_max, "float");
              else
                throw cosim::InputError("--precision: double or float, not " + precision);
            }
    }
    return 0;
  });
}
