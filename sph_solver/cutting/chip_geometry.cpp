// Chip thickness from particle positions: colour field on a grid, the chip's traced boundary split
// into inner and outer surfaces, distances between them (method in chip_geometry.hpp).
#include "cosim/cutting/chip_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <utility>

#include "chip_internal.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::cutting {
namespace {

struct Cell {
  int i = 0;
  int j = 0;
  bool operator==(const Cell&) const = default;
};

// The 8 Moore neighbours, clockwise from west (y up).
constexpr int kDi[8] = {-1, -1, 0, 1, 1, 1, 0, -1};
constexpr int kDj[8] = {0, 1, 1, 1, 0, -1, -1, -1};

int direction_of(int di, int dj) {
  for (int k = 0; k < 8; ++k) {
    if (kDi[k] == di && kDj[k] == dj) return k;
  }
  return 0;
}

// 2D cubic spline kernel, smoothing length hk (support 2 hk) [1/m^2].
double cubic_spline(double r, double hk) {
  const double q = r / hk;
  const double sigma = 10.0 / (7.0 * M_PI * hk * hk);
  if (q < 1.0) return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
  if (q < 2.0) return sigma * 0.25 * (2.0 - q) * (2.0 - q) * (2.0 - q);
  return 0.0;
}

// The colour field c on cell centres (x0 + (i + 1/2) cell, y0 + (j + 1/2) cell).
struct Grid {
  double x0 = 0, y0 = 0, cell = 0;  // [m]
  int nx = 0, ny = 0;
  std::vector<double> colour;  // [-]

  std::size_t at(int i, int j) const { return std::size_t(j) * std::size_t(nx) + std::size_t(i); }
  bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < nx && j < ny; }
  Point2 centre(Cell c) const { return {x0 + (c.i + 0.5) * cell, y0 + (c.j + 0.5) * cell}; }
  double sample(double x, double y) const {  // bilinear, clamped to the grid
    const double fi = std::clamp((x - x0) / cell - 0.5, 0.0, nx - 1.000001);
    const double fj = std::clamp((y - y0) / cell - 0.5, 0.0, ny - 1.000001);
    const int i = int(fi), j = int(fj);
    const double u = fi - i, v = fj - j;
    const int i1 = std::min(i + 1, nx - 1), j1 = std::min(j + 1, ny - 1);
    return (1 - u) * (1 - v) * colour[at(i, j)] + u * (1 - v) * colour[at(i1, j)] +
           (1 - u) * v * colour[at(i, j1)] + u * v * colour[at(i1, j1)];
  }
};

Grid colour_grid(const ChipInput& in, const std::vector<std::size_t>& chip) {
  const ChipOptions& o = in.options;
  const double support = o.kernel_support_factor * in.dx;
  double xmin = in.x[chip[0]], xmax = xmin, ymin = in.y[chip[0]], ymax = ymin;
  for (std::size_t p : chip) {
    xmin = std::min(xmin, in.x[p]), xmax = std::max(xmax, in.x[p]);
    ymin = std::min(ymin, in.y[p]), ymax = std::max(ymax, in.y[p]);
  }
  Grid g;
  g.cell = o.grid_cell_factor * in.dx;
  const double pad = support + 2 * in.dx;
  const double width = xmax - xmin + 2 * pad, height = ymax - ymin + 2 * pad;
  const double cells = (width / g.cell) * (height / g.cell);
  if (cells > double(o.max_grid_cells)) g.cell *= std::sqrt(cells / double(o.max_grid_cells));
  g.x0 = xmin - pad, g.y0 = ymin - pad;
  g.nx = int(std::ceil(width / g.cell)) + 1, g.ny = int(std::ceil(height / g.cell)) + 1;
  g.colour.assign(std::size_t(g.nx) * std::size_t(g.ny), 0.0);
  const double volume = in.dx * in.dx, hk = 0.5 * support;
  const int reach = int(std::ceil(support / g.cell)) + 1;
  for (std::size_t p : chip) {
    const int ci = int((in.x[p] - g.x0) / g.cell), cj = int((in.y[p] - g.y0) / g.cell);
    for (int j = std::max(0, cj - reach); j <= std::min(g.ny - 1, cj + reach); ++j) {
      for (int i = std::max(0, ci - reach); i <= std::min(g.nx - 1, ci + reach); ++i) {
        const Point2 c = g.centre({i, j});
        g.colour[g.at(i, j)] += volume * cubic_spline(std::hypot(c.x - in.x[p], c.y - in.y[p]), hk);
      }
    }
  }
  return g;
}

// The largest 8-connected body of c >= 1/2, holes filled (1 inside, 0 outside).
std::vector<std::uint8_t> chip_body(const Grid& g) {
  const std::size_t n = g.colour.size();
  std::vector<int> label(n, -1);
  int best = -1;
  std::size_t best_size = 0;
  std::vector<Cell> stack;
  for (int j0 = 0, id = 0; j0 < g.ny; ++j0) {
    for (int i0 = 0; i0 < g.nx; ++i0) {
      if (g.colour[g.at(i0, j0)] < 0.5 || label[g.at(i0, j0)] >= 0) continue;
      std::size_t size = 0;
      stack.assign(1, {i0, j0});
      label[g.at(i0, j0)] = id;
      while (!stack.empty()) {
        const Cell c = stack.back();
        stack.pop_back();
        ++size;
        for (int k = 0; k < 8; ++k) {
          const int i = c.i + kDi[k], j = c.j + kDj[k];
          if (!g.inside(i, j) || label[g.at(i, j)] >= 0 || g.colour[g.at(i, j)] < 0.5) continue;
          label[g.at(i, j)] = id;
          stack.push_back({i, j});
        }
      }
      if (size > best_size) best = id, best_size = size;
      ++id;
    }
  }
  // Outside = 4-connected flood from the border through cells not in the body; the rest is body.
  std::vector<std::uint8_t> body(n, 1);
  stack.clear();
  auto visit = [&](int i, int j) {
    if (g.inside(i, j) && body[g.at(i, j)] == 1 && label[g.at(i, j)] != best) {
      body[g.at(i, j)] = 0;
      stack.push_back({i, j});
    }
  };
  for (int i = 0; i < g.nx; ++i) visit(i, 0), visit(i, g.ny - 1);
  for (int j = 0; j < g.ny; ++j) visit(0, j), visit(g.nx - 1, j);
  while (!stack.empty()) {
    const Cell c = stack.back();
    stack.pop_back();
    visit(c.i - 1, c.j), visit(c.i + 1, c.j), visit(c.i, c.j - 1), visit(c.i, c.j + 1);
  }
  return body;
}

// The body's boundary cells in order (Moore-neighbour tracing, clockwise), closed implicitly.
std::vector<Cell> trace_boundary(const Grid& g, const std::vector<std::uint8_t>& body) {
  auto in_body = [&](int i, int j) { return g.inside(i, j) && body[g.at(i, j)] != 0; };
  Cell start{-1, -1};
  for (int j = 0; j < g.ny && start.i < 0; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      if (in_body(i, j)) {
        start = {i, j};
        break;
      }
    }
  }
  if (start.i < 0) return {};
  struct State {
    Cell cell;
    int back;  // direction to the outside neighbour we came from
    bool operator==(const State&) const = default;
  };
  auto step = [&](State s) {
    for (int m = 1; m <= 8; ++m) {
      const int k = (s.back + m) % 8;
      const Cell q{s.cell.i + kDi[k], s.cell.j + kDj[k]};
      if (!in_body(q.i, q.j)) continue;
      const int prev = (k + 7) % 8;
      return State{q, direction_of(s.cell.i + kDi[prev] - q.i, s.cell.j + kDj[prev] - q.j)};
    }
    return s;  // a body of one cell
  };
  const State first = step(State{start, 0});
  std::vector<Cell> loop;
  State s = first;
  const std::size_t cap = 4 * body.size() + 8;
  do {
    loop.push_back(s.cell);
    s = step(s);
  } while (!(s == first) && loop.size() < cap);
  return loop;
}

// A boundary cell centre moved onto c = 1/2 (two Newton steps along the gradient).
Point2 onto_surface(const Grid& g, Point2 p) {
  for (int it = 0; it < 2; ++it) {
    const double h = 0.5 * g.cell;
    const double gx = (g.sample(p.x + h, p.y) - g.sample(p.x - h, p.y)) / g.cell;
    const double gy = (g.sample(p.x, p.y + h) - g.sample(p.x, p.y - h)) / g.cell;
    const double g2 = gx * gx + gy * gy;
    if (g2 <= 0) break;
    const double t = (0.5 - g.sample(p.x, p.y)) / g2;
    double sx = t * gx, sy = t * gy;
    const double len = std::hypot(sx, sy), cap = 2 * g.cell;
    if (len > cap) sx *= cap / len, sy *= cap / len;
    p.x += sx, p.y += sy;
  }
  return p;
}

// Geodesic distance inside the body from the seed cells (Dijkstra, 8 neighbours) [m].
std::vector<double> geodesic(const Grid& g, const std::vector<std::uint8_t>& body,
                             const std::vector<Cell>& seeds) {
  std::vector<double> dist(body.size(), INFINITY);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (Cell c : seeds) dist[g.at(c.i, c.j)] = 0, queue.push({0.0, g.at(c.i, c.j)});
  while (!queue.empty()) {
    const auto [d, a] = queue.top();
    queue.pop();
    if (d > dist[a]) continue;
    const int i0 = int(a % std::size_t(g.nx)), j0 = int(a / std::size_t(g.nx));
    for (int k = 0; k < 8; ++k) {
      const int i = i0 + kDi[k], j = j0 + kDj[k];
      if (!g.inside(i, j) || body[g.at(i, j)] == 0) continue;
      const double nd = d + g.cell * ((kDi[k] != 0 && kDj[k] != 0) ? M_SQRT2 : 1.0);
      if (nd < dist[g.at(i, j)]) dist[g.at(i, j)] = nd, queue.push({nd, g.at(i, j)});
    }
  }
  return dist;
}

// Nearest point of a polyline to q: distance, arc length there, and whether it is an end.
struct Nearest {
  double distance = INFINITY;
  double arc = 0;
  Point2 point;
  bool at_end = false;
};

Nearest nearest_on(const std::vector<Point2>& line, const std::vector<double>& arc, Point2 q) {
  Nearest best;
  for (std::size_t k = 0; k + 1 < line.size(); ++k) {
    const Point2 a = line[k], b = line[k + 1];
    const double ex = b.x - a.x, ey = b.y - a.y, e2 = ex * ex + ey * ey;
    const double t =
        e2 > 0 ? std::clamp(((q.x - a.x) * ex + (q.y - a.y) * ey) / e2, 0.0, 1.0) : 0.0;
    const Point2 p{a.x + t * ex, a.y + t * ey};
    const double d = std::hypot(q.x - p.x, q.y - p.y);
    if (d < best.distance) {
      best = {d, arc[k] + t * (arc[k + 1] - arc[k]), p,
              (k == 0 && t == 0.0) || (k + 2 == line.size() && t == 1.0)};
    }
  }
  return best;
}

std::vector<double> arc_lengths(const std::vector<Point2>& line) {
  std::vector<double> arc(line.size(), 0.0);
  for (std::size_t k = 1; k < line.size(); ++k) {
    arc[k] = arc[k - 1] + std::hypot(line[k].x - line[k - 1].x, line[k].y - line[k - 1].y);
  }
  return arc;
}

// The points of a line averaged over a centred window of arc length, half-width at most half
// (narrower at the ends, which stay where they are).
std::vector<Point2> smoothed(const std::vector<Point2>& line, double half) {
  const std::vector<double> arc = arc_lengths(line);
  std::vector<Point2> out(line.size());
  std::size_t lo = 0, hi = 0;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const double w = std::min({half, arc[k], arc.back() - arc[k]});
    while (lo < k && arc[lo] < arc[k] - w) ++lo;
    while (hi + 1 < line.size() && arc[hi + 1] <= arc[k] + w) ++hi;
    hi = std::max(hi, k);
    double sx = 0, sy = 0, n = 0;
    for (std::size_t j = lo; j <= hi; ++j) {
      if (std::abs(arc[j] - arc[k]) <= w) sx += line[j].x, sy += line[j].y, n += 1;
    }
    out[k] = {sx / n, sy / n};
  }
  return out;
}

void measure_thickness(const ChipInput& in, const RakeFrame& rake, ChipMeasure& out) {
  const ChipOptions& o = in.options;
  const double h = in.uncut_chip_thickness, y_cut = in.surface_y + o.root_margin_fraction * h;
  std::vector<std::size_t> chip;
  for (std::size_t p = 0; p < in.x.size(); ++p) {
    const Point2 q{in.x[p], in.y[p]};
    if (q.y > y_cut && rake.ahead(q) > -in.dx &&
        std::hypot(q.x - in.rake_point.x, q.y - in.rake_point.y) <= o.chip_reach_fraction * h) {
      chip.push_back(p);
    }
  }
  if (chip.empty()) {
    out.reason = "no chip yet: no particle above the cut line y = surface_y + " +
                 with_unit(o.root_margin_fraction * h, "m") +
                 " (root_margin_fraction x h) ahead of the rake face";
    return;
  }
  const Grid g = colour_grid(in, chip);
  if (g.cell > 0.5 * in.dx) {
    out.reason = "the particles above the cut line spread over " + with_unit(g.nx * g.cell, "m") +
                 " x " + with_unit(g.ny * g.cell, "m") +
                 ", more than options.max_grid_cells cells of dx / 2";
    return;
  }
  const std::vector<std::uint8_t> body = chip_body(g);
  const std::vector<Cell> loop = trace_boundary(g, body);
  if (loop.size() < 4) {
    out.reason = "no chip yet: the particles above the cut line form no body (colour < 1/2)";
    return;
  }
  for (std::size_t p : chip) {
    const int i = int((in.x[p] - g.x0) / g.cell), j = int((in.y[p] - g.y0) / g.cell);
    if (body[g.at(i, j)] != 0) ++out.chip_particles;
  }
  // The root: the run of boundary cells within dx of the cut line nearest rake_point.
  const std::size_t n = loop.size();
  std::vector<char> low(n);
  for (std::size_t k = 0; k < n; ++k) low[k] = g.centre(loop[k]).y < y_cut + in.dx;
  const auto unflagged = std::find(low.begin(), low.end(), 0);
  if (unflagged == low.end() || std::find(low.begin(), low.end(), 1) == low.end()) {
    out.reason = std::string("no formed chip: the body above the cut line ") +
                 (unflagged == low.end() ? "is no thicker than dx" : "does not reach the cut line");
    return;
  }
  const std::size_t z = std::size_t(unflagged - low.begin());
  std::size_t root_a = 0, root_b = 0;
  double best = INFINITY;
  for (std::size_t m = 1; m <= n; ++m) {
    const std::size_t k = (z + m) % n;
    if (!low[k] || low[(k + n - 1) % n]) continue;  // k starts a run
    std::size_t e = k;
    double sx = 0, sy = 0, count = 0;
    for (; low[e]; e = (e + 1) % n) {
      const Point2 c = g.centre(loop[e]);
      sx += c.x, sy += c.y, count += 1;
    }
    const double d = std::hypot(sx / count - in.rake_point.x, sy / count - in.rake_point.y);
    if (d < best) best = d, root_a = k, root_b = (e + n - 1) % n;
  }
  // The rest of the boundary, from corner root_b round to corner root_a.
  std::vector<Cell> path;
  for (std::size_t k = root_b;; k = (k + 1) % n) {
    path.push_back(loop[k]);
    if (k == root_a) break;
  }
  std::vector<Cell> root_cells;
  for (std::size_t k = root_a;; k = (k + 1) % n) {
    root_cells.push_back(loop[k]);
    if (k == root_b) break;
  }
  const std::vector<double> dist = geodesic(g, body, root_cells);
  // The tip: the middle of the stretch of boundary within dx of the largest geodesic distance
  // (the middle of a square end, the apex of a round one).
  auto far = [&](std::size_t k) { return dist[g.at(path[k].i, path[k].j)]; };
  std::size_t tip = 0;
  for (std::size_t k = 0; k < path.size(); ++k) tip = far(k) > far(tip) ? k : tip;
  std::size_t first = tip, last = tip;
  while (first > 0 && far(first - 1) >= far(tip) - in.dx) --first;
  while (last + 1 < path.size() && far(last + 1) >= far(tip) - in.dx) ++last;
  tip = (first + last) / 2;
  // The two sides, each from the root to the tip.
  std::vector<Point2> inner, outer;
  for (std::size_t k = 0; k < path.size(); ++k) {
    const Point2 p = onto_surface(g, g.centre(path[k]));
    if (k <= tip) inner.push_back(p);
    if (k >= tip) outer.push_back(p);
  }
  std::reverse(outer.begin(), outer.end());  // root_a .. tip
  if (rake.ahead(g.centre(path.front())) > rake.ahead(g.centre(path.back()))) {
    std::swap(inner, outer);
  }
  if (inner.size() < 2 || outer.size() < 2) {
    out.reason = "no formed chip: the chip's boundary has no inner or outer surface";
    return;
  }
  inner = smoothed(inner, o.inner_smoothing_half_width_factor * in.dx);
  const std::vector<double> s_inner = arc_lengths(inner), a_outer = arc_lengths(outer);
  // Thickness at each outer point; the formed chip leaves out the first and last stretches of
  // both surfaces.
  out.chip_length = s_inner.back();
  const double lo_cut = o.root_exclusion_fraction * h, hi_cut = o.tip_exclusion_fraction * h;
  out.profile.resize(outer.size());
  for (std::size_t k = 0; k < outer.size(); ++k) {
    const Nearest q = nearest_on(inner, s_inner, outer[k]);
    ThicknessSample& t = out.profile[k];
    t.position = q.arc, t.thickness_raw = q.distance, t.outer_point = outer[k];
    t.inner_point = q.point;
    t.formed = !q.at_end && q.arc >= lo_cut && q.arc <= out.chip_length - hi_cut &&
               a_outer[k] >= lo_cut && a_outer[k] <= a_outer.back() - hi_cut;
  }
  // The boxcar along the outer surface's arc length.
  const double half = o.smoothing_half_width_factor * in.dx;
  std::size_t lo = 0, hi = 0;
  double sum = 0;
  for (std::size_t k = 0; k < outer.size(); ++k) {
    while (hi < outer.size() && a_outer[hi] <= a_outer[k] + half)
      sum += out.profile[hi++].thickness_raw;
    while (a_outer[lo] < a_outer[k] - half) sum -= out.profile[lo++].thickness_raw;
    out.profile[k].thickness = sum / double(hi - lo);
  }
  std::vector<std::pair<double, double>> formed;  // (position, thickness)
  for (const ThicknessSample& t : out.profile) {
    if (t.formed) formed.push_back({t.position, t.thickness});
  }
  out.surface_points = formed.size();
  if (formed.size() < 2) {
    out.reason = "no formed chip: the chip is " + with_unit(out.chip_length, "m") +
                 " long from the cut line, the root and tip exclusions take " +
                 with_unit(lo_cut + hi_cut, "m");
    return;
  }
  std::sort(formed.begin(), formed.end());
  out.thickness_max = out.thickness_min = formed[0].second;
  double integral = 0;
  for (std::size_t k = 0; k < formed.size(); ++k) {
    out.thickness_max = std::max(out.thickness_max, formed[k].second);
    out.thickness_min = std::min(out.thickness_min, formed[k].second);
    if (k > 0) {
      integral +=
          0.5 * (formed[k].second + formed[k - 1].second) * (formed[k].first - formed[k - 1].first);
    }
  }
  out.formed_length = formed.back().first - formed.front().first;
  double mean = 0;
  for (const auto& f : formed) mean += f.second / double(formed.size());
  out.thickness_mean = out.formed_length > 0 ? integral / out.formed_length : mean;
  out.valid = true;
  out.compression_ratio = h / out.thickness_mean;
  out.shear_angle_from_thickness = merchant_shear_angle(out.compression_ratio, in.rake_angle);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError("measure_chip: " + what);
}

void validate(const ChipInput& in) {
  require(in.x.size() == in.y.size(),
          "x and y have different lengths (x: " + std::to_string(in.x.size()) +
              ", y: " + std::to_string(in.y.size()) + ")");
  require(!in.x.empty(), "no particles (x and y are empty)");
  require(std::isfinite(in.dx) && in.dx > 0,
          "dx must be a positive particle spacing, got " + with_unit(in.dx, "m"));
  require(std::isfinite(in.uncut_chip_thickness) && in.uncut_chip_thickness > 0,
          "uncut_chip_thickness must be positive, got " + with_unit(in.uncut_chip_thickness, "m"));
  require(std::isfinite(in.surface_y), "surface_y is not finite");
  require(std::isfinite(in.rake_point.x) && std::isfinite(in.rake_point.y),
          "rake_point is not finite");
  require(std::isfinite(in.rake_angle) && std::abs(in.rake_angle) < 0.5 * M_PI,
          "rake_angle must be in (-pi/2, pi/2), got " + with_unit(in.rake_angle, "rad"));
  for (std::size_t p = 0; p < in.x.size(); ++p) {
    require(std::isfinite(in.x[p]), "x[" + std::to_string(p) + "] is not finite");
    require(std::isfinite(in.y[p]), "y[" + std::to_string(p) + "] is not finite");
  }
  const auto& r = in.plastic_strain_rate;
  require(r.empty() || r.size() == in.x.size(),
          "plastic_strain_rate has " + std::to_string(r.size()) + " values for " +
              std::to_string(in.x.size()) + " particles (give one each, or none)");
  for (std::size_t p = 0; p < r.size(); ++p) {
    require(std::isfinite(r[p]) && r[p] >= 0,
            "plastic_strain_rate[" + std::to_string(p) + "] must be finite and >= 0 [1/s]");
  }
  const ChipOptions& o = in.options;
  require(o.root_margin_fraction >= 0 && o.root_exclusion_fraction >= 0 &&
              o.tip_exclusion_fraction >= 0 && o.smoothing_half_width_factor >= 0 &&
              o.inner_smoothing_half_width_factor >= 0,
          "options: margins, exclusions and smoothing must be >= 0");
  require(o.kernel_support_factor >= 1 && o.kernel_support_factor <= 4,
          "options.kernel_support_factor must be in [1, 4]");
  require(o.grid_cell_factor > 0 && o.grid_cell_factor <= 1 && o.max_grid_cells >= 1024,
          "options.grid_cell_factor must be in (0, 1], max_grid_cells >= 1024");
  require(o.chip_reach_fraction > 0, "options.chip_reach_fraction must be > 0");
  require(o.strain_rate_search_fraction > 0 && std::isfinite(o.strain_rate_rake_clearance),
          "options: strain_rate_search_fraction must be > 0, the clearance finite");
}

}  // namespace

double merchant_shear_angle(double compression_ratio, double rake_angle) {
  if (!(compression_ratio > 0) || !std::isfinite(compression_ratio)) {
    throw InputError("merchant_shear_angle: compression ratio r must be positive, got " +
                     with_unit(compression_ratio, ""));
  }
  if (!(std::abs(rake_angle) < 0.5 * M_PI)) {
    throw InputError("merchant_shear_angle: rake_angle must be in (-pi/2, pi/2) [rad]");
  }
  return std::atan2(compression_ratio * std::cos(rake_angle),
                    1.0 - compression_ratio * std::sin(rake_angle));
}

ChipMeasure measure_chip(const ChipInput& input) {
  validate(input);
  const RakeFrame rake(input.rake_point, input.rake_angle);
  ChipMeasure out;
  measure_thickness(input, rake, out);
  measure_shear_zone(input, rake, out);
  return out;
}

}  // namespace cosim::cutting
