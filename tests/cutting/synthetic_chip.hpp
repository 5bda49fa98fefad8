// Synthetic cuts for the chip-measure tests: a workpiece block and a chip of known shape sampled
// on a square lattice of spacing dx, optionally jittered.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "cosim/cutting/chip_geometry.hpp"

namespace cosim::cutting::synthetic {

constexpr double um = 1e-6;  // [m]

// The cut's frame: uncut surface at y = 0, h = 100 um, the rake face through a point 5 um above
// the cut depth (where an edge of radius 5 um would meet it).
struct CutFrame {
  double dx = 2.5 * um;            // [m]
  double gamma = 0;                // rake angle [rad]
  double surface_y = 0;            // [m]
  double h = 100 * um;             // uncut chip thickness [m]
  Point2 rake_point{0, -95 * um};  // [m]

  double along(Point2 p) const {  // up the rake face [m]
    return -(p.x - rake_point.x) * std::sin(gamma) + (p.y - rake_point.y) * std::cos(gamma);
  }
  double ahead(Point2 p) const {  // distance ahead of the rake face [m]
    return (p.x - rake_point.x) * std::cos(gamma) + (p.y - rake_point.y) * std::sin(gamma);
  }
  Point2 on_rake(double u, double d) const {  // the point u up and d ahead of rake_point [m]
    return {rake_point.x - u * std::sin(gamma) + d * std::cos(gamma),
            rake_point.y + u * std::cos(gamma) + d * std::sin(gamma)};
  }
};

struct SyntheticCut {
  CutFrame frame;
  std::vector<double> x, y;                 // [m]
  std::vector<char> is_chip;                // built as chip (above the surface), not workpiece
  std::vector<double> plastic_strain_rate;  // [1/s], empty unless set by a test

  ChipInput input() const {
    ChipInput in;
    in.x = x, in.y = y, in.plastic_strain_rate = plastic_strain_rate;
    in.dx = frame.dx, in.surface_y = frame.surface_y, in.uncut_chip_thickness = frame.h;
    in.rake_point = frame.rake_point, in.rake_angle = frame.gamma;
    return in;
  }
  // Chip particles above the documented cut line y = surface_y + h / 2.
  std::size_t chip_above_cut_line() const {
    std::size_t n = 0;
    for (std::size_t p = 0; p < x.size(); ++p) {
      n += is_chip[p] && y[p] > frame.surface_y + 0.5 * frame.h;
    }
    return n;
  }
};

// Lattice points (x, y) = ((i + 1/2) dx, (j + 1/2) dx) + offset over a box; the workpiece is the
// block y <= surface_y ahead of the rake face, down to 3 h, 1.2 mm long, and the machined part
// behind the tool below the cut depth; the chip is where chip_shape holds and y > surface_y.
inline SyntheticCut make_cut(const CutFrame& f, const std::function<bool(Point2)>& chip_shape,
                             double jitter_fraction = 0.0, std::uint64_t seed = 1,
                             Point2 offset = {0, 0}) {
  SyntheticCut cut;
  cut.frame = f;
  std::mt19937_64 random(seed);
  auto uniform = [&] { return double(random() >> 11) * 0x1.0p-53 * 2.0 - 1.0; };  // [-1, 1)
  const double x_lo = f.rake_point.x - 400 * um, x_hi = f.rake_point.x + 1200 * um;
  const double y_lo = f.surface_y - 3 * f.h, y_hi = f.surface_y + 1500 * um;
  const int ni = int(std::ceil((x_hi - x_lo) / f.dx)), nj = int(std::ceil((y_hi - y_lo) / f.dx));
  const double ix0 = std::floor(x_lo / f.dx), jy0 = std::floor((y_lo - f.surface_y) / f.dx);
  for (int j = 0; j <= nj; ++j) {
    for (int i = 0; i <= ni; ++i) {
      const Point2 p{(ix0 + i + 0.5) * f.dx + offset.x,
                     f.surface_y + (jy0 + j + 0.5) * f.dx + offset.y};
      if (p.y < y_lo || p.x > x_hi) continue;
      const bool block = p.y <= f.surface_y && f.ahead(p) >= 0;
      const bool machined = p.y <= f.surface_y - f.h;
      const bool chip = p.y > f.surface_y && chip_shape(p);
      if (!block && !machined && !chip) continue;
      cut.x.push_back(p.x + jitter_fraction * f.dx * uniform());
      cut.y.push_back(p.y + jitter_fraction * f.dx * uniform());
      cut.is_chip.push_back(chip);
    }
  }
  return cut;
}

// A straight chip of thickness t along the rake face, up to length above the rake point.
inline std::function<bool(Point2)> straight_chip(const CutFrame& f, double t, double length) {
  return [f, t, length](Point2 p) {
    const double d = f.ahead(p);
    return d >= 0 && d < t && f.along(p) <= length;
  };
}

// A serrated chip on the rake face: thickness a triangle wave between t_min and t_max.
inline std::function<bool(Point2)> serrated_chip(const CutFrame& f, double t_min, double t_max,
                                                 double period, double length) {
  return [=](Point2 p) {
    const double u = f.along(p), phase = u / period - std::floor(u / period);
    const double t = t_min + (t_max - t_min) * (1.0 - std::abs(2.0 * phase - 1.0));
    const double d = f.ahead(p);
    return d >= 0 && d < t && u <= length;
  };
}

// A chip straight up the rake face to u_leave, then curling away from it round a centre ahead
// of the face: its rake side has radius radius + t, its free side radius, over sweep [rad].
inline std::function<bool(Point2)> curled_chip(const CutFrame& f, double t, double radius,
                                               double u_leave, double sweep) {
  const Point2 centre = f.on_rake(u_leave, radius + t);
  return [=](Point2 p) {
    const double u = f.along(p), d = f.ahead(p);
    if (u <= u_leave) return d >= 0 && d < t;
    const double ex = p.x - centre.x, ey = p.y - centre.y, rho = std::hypot(ex, ey);
    // Angle from the leaving point's direction (-normal) towards the rake face's tangent.
    const double c = -(ex * std::cos(f.gamma) + ey * std::sin(f.gamma));
    const double s = -ex * std::sin(f.gamma) + ey * std::cos(f.gamma);
    const double theta = std::atan2(s, c);
    return rho >= radius && rho < radius + t && theta >= 0 && theta <= sweep;
  };
}

}  // namespace cosim::cutting::synthetic
