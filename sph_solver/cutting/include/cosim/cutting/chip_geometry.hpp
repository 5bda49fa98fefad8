// Chip measures of an orthogonal cut from particle positions: the chip thickness (max, min, mean
// over the serrations and a profile along the chip) and the shear angle (Merchant, strain rate).
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace cosim::cutting {

// Method (docs/cutting_measures.md says more). The workpiece frame: the tool moves in +x, the
// uncut surface is y = surface_y, the uncut chip thickness h; the rake face is the line through
// rake_point with direction (-sin gamma, cos gamma) up; "ahead" of it means on its +x side.
//  1. Chip particles: ahead of the rake face (signed distance > -dx), above the cut line
//     y_cut = surface_y + root_margin_fraction * h (the root in the primary shear zone is left
//     out; the workpiece below never counts) and within chip_reach_fraction h of rake_point.
//  2. Their colour field c = sum dx^2 W(|x - x_p|) (cubic spline, support kernel_support_factor
//     dx) on a grid of cell grid_cell_factor dx; the chip is the largest 8-connected body of
//     c >= 1/2 with its holes filled. c = 1/2 lies half a spacing beyond the outermost particle
//     centres (each particle owns dx^2), gaps left by jitter are closed and a lone particle
//     (c <= 0.46 at the default support) never makes a surface.
//  3. Its boundary, traced in order (Moore neighbours) and moved onto c = 1/2 by two Newton steps,
//     is split into: the root (the run of boundary points within dx of the cut line nearest
//     rake_point); the tip (the middle of the boundary stretch within dx of the largest geodesic
//     distance from the root inside the chip); the inner surface (root corner nearer the rake face
//     -> tip) and the outer (free) surface (tip -> the other root corner). The inner surface may
//     leave the rake face (curl).
//  4. The inner surface, the smooth sliding side, is averaged over a window of its arc length of
//     half-width inner_smoothing_half_width_factor dx (else a lattice's steps catch the nearest
//     points). At each outer-surface point the thickness is its distance to the nearest point of
//     the inner surface; its position along the chip is that nearest point's arc length on the
//     inner surface from the cut line. An outer point is in the formed chip if its nearest inner
//     point is not an end of the inner surface (the point faces the root or the tip) and both that
//     position and the point's own arc length on the outer surface are at least
//     root_exclusion_fraction h from the cut line and tip_exclusion_fraction h from the tip.
//  5. The thickness is smoothed by a boxcar along the outer surface's arc length, half-width
//     smoothing_half_width_factor dx (one stray particle moves a window, not the result);
//     thickness_max / _min are the extremes of the smoothed profile over the formed chip,
//     thickness_mean its integral over the position along the chip divided by that length.
// Shear angle from the strain rate: the band y in [surface_y - h, surface_y] ahead of the rake
// face (signed distance in [strain_rate_rake_clearance, strain_rate_search_fraction h]) is cut
// into horizontal slices of about dx (3 to 50). In each slice the rate is averaged over +-2 dx in
// x (a spike on one particle is diluted) and the peak of that average found; the slice's point is
// the centroid, weighted by the averaged rate, of the slice's particles at >= 1/2 of that peak
// within 1/4 h (at least 3 dx) of it in x. A slice gives no point if its rate is zero or if that
// cluster comes within dx of the clearance (cut off by the tool or the clearance, so biased; the
// secondary shear zone on the rake face, where it is hotter than the primary zone, is kept out by
// a clearance of a few dx). A line x = a + b y is fitted through the slice points by least
// squares, dropping points off by more than max(2 dx, 3 robust sigma) and refitting; the angle
// is atan2(1, b) from +x. Fewer than 3 points (e.g. the field is all zero), kept points spanning
// less than h / 3 in y or scattering by more than dx (robust sigma) about the line, or a line
// leaning back over the tool (b <= 0) give NaN and a reason.

struct Point2 {
  double x = 0;  // [m]
  double y = 0;  // [m]
};

// The method's knobs (dimensionless factors of h or dx); the defaults are those documented above.
struct ChipOptions {
  double root_margin_fraction = 0.5;         // [-] cut line above the uncut surface, times h
  double chip_reach_fraction = 20.0;         // [-] chip within this times h of rake_point
  double root_exclusion_fraction = 1.0;      // [-] formed chip starts this times h past the cut
  double tip_exclusion_fraction = 1.0;       // [-] and ends this times h before the chip's tip
  double smoothing_half_width_factor = 1.0;  // [-] thickness boxcar half-width, times dx
  double inner_smoothing_half_width_factor = 3.0;  // [-] inner surface boxcar, times dx
  double kernel_support_factor = 2.0;              // [-] colour kernel support radius, times dx
  double grid_cell_factor = 0.25;  // [-] grid cell size, times dx (coarsened if needed)
  std::size_t max_grid_cells = std::size_t{1} << 24;  // [-] grid limit (cells over dx/2: invalid)
  double strain_rate_search_fraction = 5.0;  // [-] band reach ahead of the rake face, times h
  double strain_rate_rake_clearance = 0.0;   // [m] band starts this far ahead of the rake face
};

// One state of the cut. The spans must outlive the call; nothing is kept.
struct ChipInput {
  std::span<const double> x;                    // particle positions [m]
  std::span<const double> y;                    // particle positions [m]
  std::span<const double> plastic_strain_rate;  // per particle [1/s], or empty
  double dx = 0;                                // particle spacing [m]
  double surface_y = 0;                         // the uncut top surface [m]
  double uncut_chip_thickness = 0;              // h [m]
  Point2 rake_point;                            // a point on the rake face [m]
  double rake_angle = 0;                        // gamma [rad], 0 = rake face vertical
  ChipOptions options;
};

// One outer (free) surface point of the chip, in order from the root to the tip.
struct ThicknessSample {
  double position = 0;       // along the inner surface from the cut line [m]
  double thickness = 0;      // smoothed distance to the inner surface [m]
  double thickness_raw = 0;  // before smoothing [m]
  Point2 outer_point;        // on the free surface (c = 1/2) [m]
  Point2 inner_point;        // its nearest point on the inner surface [m]
  bool formed = false;       // counted in thickness_max/_min/_mean (root and tip excluded)
};

struct ChipMeasure {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();

  bool valid = false;                    // a formed chip was found and measured
  std::string reason;                    // why not, when !valid
  double thickness_max = nan;            // h_ch,max, at the teeth [m]
  double thickness_min = nan;            // h_ch,min, at the valleys [m]
  double thickness_mean = nan;           // mean over the position along the formed chip [m]
  double chip_length = 0;                // along the inner surface, cut line to the tip's end [m]
  double formed_length = 0;              // length along the chip of the formed part measured [m]
  std::size_t chip_particles = 0;        // particles in the chip (above the cut line) [-]
  std::size_t surface_points = 0;        // outer-surface points of the formed part used [-]
  std::vector<ThicknessSample> profile;  // the whole outer surface, root to tip
  double compression_ratio = nan;        // r = h / thickness_mean [-]
  double shear_angle_from_thickness = nan;  // Merchant's phi from r and gamma [rad]

  bool strain_rate_valid = false;             // the shear zone was found in plastic_strain_rate
  std::string strain_rate_reason;             // why not, when !strain_rate_valid
  double shear_angle_from_strain_rate = nan;  // angle of the primary shear zone to +x [rad]
  Point2 shear_zone_at_cut_depth{nan, nan};   // the fitted line at y = surface_y - h [m]
  Point2 shear_zone_at_surface{nan, nan};     // the fitted line at y = surface_y [m]
  std::size_t shear_zone_points = 0;          // slice points kept by the fit [-]
};

// Merchant's geometric relation tan(phi) = r cos(gamma) / (1 - r sin(gamma)), r = h / h_ch.
// Returns phi in (0, pi) [rad]; InputError unless r > 0 and gamma is in (-pi/2, pi/2).
double merchant_shear_angle(double compression_ratio, double rake_angle);

// Measures the chip and, when plastic_strain_rate is given, the shear zone. InputError for
// impossible inputs (naming the field); a cut without a formed chip yet is valid = false.
ChipMeasure measure_chip(const ChipInput& input);

}  // namespace cosim::cutting
