// Shared by the two sources of cosim_sph_cutting (not installed): the rake face's frame and the
// shear-zone measure.
#pragma once

#include <cmath>

#include "cosim/cutting/chip_geometry.hpp"

namespace cosim::cutting {

// The rake face: a line through origin, tangent (-sin gamma, cos gamma) up the face and normal
// (cos gamma, sin gamma) into the chip (+x side).
struct RakeFrame {
  RakeFrame(Point2 point, double rake_angle)
      : origin(point),
        tangent{-std::sin(rake_angle), std::cos(rake_angle)},
        normal{std::cos(rake_angle), std::sin(rake_angle)} {}
  double along(Point2 p) const {  // up the rake face from origin [m]
    return (p.x - origin.x) * tangent.x + (p.y - origin.y) * tangent.y;
  }
  double ahead(Point2 p) const {  // signed distance from the rake face, > 0 on the chip side [m]
    return (p.x - origin.x) * normal.x + (p.y - origin.y) * normal.y;
  }
  Point2 origin;   // [m]
  Point2 tangent;  // [-]
  Point2 normal;   // [-]
};

// Fills the strain-rate fields of out (method in chip_geometry.hpp); input already checked.
void measure_shear_zone(const ChipInput& input, const RakeFrame& rake, ChipMeasure& out);

}  // namespace cosim::cutting
