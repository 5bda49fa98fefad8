// The primary shear zone from the plastic strain rate: per-slice peaks between the cut depth and
// the uncut surface, a robust straight-line fit, its angle to the cutting direction.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "chip_internal.hpp"

namespace cosim::cutting {
namespace {

struct Line {
  double a = 0;  // x at y = 0 [m]
  double b = 0;  // dx/dy [-]
};

// Least squares x = a + b y through the kept points; false if they do not span y.
bool fit(const std::vector<Point2>& p, const std::vector<char>& keep, Line& line) {
  double n = 0, sy = 0, sx = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (keep[k]) n += 1, sy += p[k].y, sx += p[k].x;
  }
  if (n < 2) return false;
  const double my = sy / n, mx = sx / n;
  double syy = 0, sxy = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (keep[k]) syy += (p[k].y - my) * (p[k].y - my), sxy += (p[k].y - my) * (p[k].x - mx);
  }
  if (!(syy > 0)) return false;
  line.b = sxy / syy;
  line.a = mx - line.b * my;
  return true;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace

void measure_shear_zone(const ChipInput& in, const RakeFrame& rake, ChipMeasure& out) {
  const auto& rate = in.plastic_strain_rate;
  if (rate.empty()) {
    out.strain_rate_reason = "no plastic_strain_rate given";
    return;
  }
  const ChipOptions& o = in.options;
  const double h = in.uncut_chip_thickness, y_lo = in.surface_y - h;
  const int slices = std::clamp(int(std::lround(h / in.dx)), 3, 50);
  const double slice_height = h / slices;
  const double reach = o.strain_rate_search_fraction * h;
  auto slice_of = [&](std::size_t p) {
    const Point2 q{in.x[p], in.y[p]};
    const double d = rake.ahead(q);
    if (q.y < y_lo || q.y > in.surface_y || d < o.strain_rate_rake_clearance || d > reach) {
      return -1;
    }
    return std::min(slices - 1, int((q.y - y_lo) / slice_height));
  };
  // Each slice's particles by x, their rate averaged over +-2 dx in x (a spike on one particle is
  // diluted), the peak of that, and the weighted centroid of its half-maximum cluster.
  struct Sample {
    double x, y, rate, smooth;  // [m], [m], [1/s], [1/s]
  };
  std::vector<std::vector<Sample>> slice(slices);
  for (std::size_t p = 0; p < rate.size(); ++p) {
    const int s = slice_of(p);
    if (s >= 0) slice[s].push_back({in.x[p], in.y[p], rate[p], 0.0});
  }
  const double half = 2 * in.dx, window = std::max(0.25 * h, 3 * in.dx);
  std::vector<Point2> points;
  for (std::vector<Sample>& row : slice) {
    std::sort(row.begin(), row.end(), [](const Sample& a, const Sample& b) { return a.x < b.x; });
    std::size_t lo = 0, hi = 0, top = 0;
    double sum = 0;
    for (std::size_t k = 0; k < row.size(); ++k) {
      while (hi < row.size() && row[hi].x <= row[k].x + half) sum += row[hi++].rate;
      while (row[lo].x < row[k].x - half) sum -= row[lo++].rate;
      row[k].smooth = sum / double(hi - lo);
      if (row[k].smooth > row[top].smooth) top = k;
    }
    if (row.empty() || !(row[top].smooth > 0)) continue;
    double w = 0, wx = 0, wy = 0;
    bool cut_off = false;  // the cluster reaches the clearance: truncated, so biased
    for (const Sample& q : row) {
      if (q.smooth < 0.5 * row[top].smooth || std::abs(q.x - row[top].x) > window) continue;
      w += q.smooth, wx += q.smooth * q.x, wy += q.smooth * q.y;
      cut_off = cut_off || rake.ahead({q.x, q.y}) < o.strain_rate_rake_clearance + in.dx;
    }
    if (!cut_off) points.push_back({wx / w, wy / w});
  }
  if (points.size() < 3) {
    out.strain_rate_reason =
        "plastic_strain_rate gives a shear-zone point in only " + std::to_string(points.size()) +
        " of the " + std::to_string(slices) +
        " slices between y = surface_y - h and surface_y ahead of the rake face (it is zero, or "
        "peaks at the rake face): no shear zone to fit";
    return;
  }
  // Fit, drop the points off by more than max(2 dx, 3 robust sigma), refit until none change.
  std::vector<char> keep(points.size(), 1);
  Line line;
  for (int iteration = 0; iteration < 10; ++iteration) {
    if (!fit(points, keep, line)) break;
    std::vector<double> residual(points.size()), kept;
    for (std::size_t k = 0; k < points.size(); ++k) {
      residual[k] = points[k].x - (line.a + line.b * points[k].y);
      if (keep[k]) kept.push_back(residual[k]);
    }
    const double mid = median(kept);
    for (double& r : kept) r = std::abs(r - mid);
    const double limit = std::max(2 * in.dx, 3 * 1.4826 * median(kept));
    bool changed = false;
    for (std::size_t k = 0; k < points.size(); ++k) {
      const char now = std::abs(residual[k]) <= limit;
      changed = changed || now != keep[k];
      keep[k] = now;
    }
    if (!changed) break;
  }
  out.shear_zone_points = std::size_t(std::count(keep.begin(), keep.end(), 1));
  std::string failure;
  if (out.shear_zone_points < 3 || !fit(points, keep, line)) {
    failure = "the slice peaks of plastic_strain_rate do not lie on a line";
  } else {
    std::vector<double> spread;
    double y_min = in.surface_y, y_max = y_lo;
    for (std::size_t k = 0; k < points.size(); ++k) {
      if (!keep[k]) continue;
      spread.push_back(std::abs(points[k].x - (line.a + line.b * points[k].y)));
      y_min = std::min(y_min, points[k].y), y_max = std::max(y_max, points[k].y);
    }
    if (y_max - y_min < h / 3) {
      failure = "the shear-zone points kept span less than h / 3 of the band";
    } else if (1.4826 * median(spread) > in.dx) {
      failure = "the slice peaks of plastic_strain_rate scatter by more than dx about a line";
    } else if (!(line.b > 0)) {
      failure = "the line through the slice peaks of plastic_strain_rate leans back over the tool";
    }
  }
  if (!failure.empty()) {
    out.strain_rate_reason = failure;
    out.shear_zone_points = 0;
    return;
  }
  out.strain_rate_valid = true;
  out.shear_angle_from_strain_rate = std::atan2(1.0, line.b);
  out.shear_zone_at_cut_depth = {line.a + line.b * y_lo, y_lo};
  out.shear_zone_at_surface = {line.a + line.b * in.surface_y, in.surface_y};
}

}  // namespace cosim::cutting
