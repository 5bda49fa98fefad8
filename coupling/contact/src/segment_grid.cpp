// Builds the broad-phase grid on the backend: per-segment cell ranges, a scan for the offsets,
// a stable sort of (cell, segment) pairs, cell ranges, and an inside flag for empty cells.
#include "cosim/contact/segment_grid.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/units.hpp"

namespace cosim::contact {

namespace {

// The rectangle of lists (columns x0..x1, rows y0..y1) that segment s is entered in: the cells its
// bounding box, grown by `grow`, meets (columns = 1 for the row bands).
struct SegmentCover {
  ToolBoundaryView tool;
  double origin_x, origin_y, cell_size, grow;
  std::uint32_t columns, rows;

  COSIM_HD std::uint32_t index(double v, double origin, std::uint32_t n) const {
    const double f = floor((v - origin) / cell_size);
    return f < 0.0 ? 0u : (f >= double(n) ? n - 1 : std::uint32_t(f));
  }
  COSIM_HD void range(std::size_t s, std::uint32_t& x0, std::uint32_t& x1, std::uint32_t& y0,
                      std::uint32_t& y1) const {
    const Vec2 a = tool.node(tool.node_a(s)), b = tool.node(tool.node_b(s));
    y0 = index(fmin(a.y, b.y) - grow, origin_y, rows);
    y1 = index(fmax(a.y, b.y) + grow, origin_y, rows);
    if (columns == 1) {
      x0 = x1 = 0;
    } else {
      x0 = index(fmin(a.x, b.x) - grow, origin_x, columns);
      x1 = index(fmax(a.x, b.x) + grow, origin_x, columns);
    }
  }
  COSIM_HD std::uint32_t count(std::size_t s) const {
    std::uint32_t x0, x1, y0, y1;
    range(s, x0, x1, y0, y1);
    return (x1 - x0 + 1) * (y1 - y0 + 1);
  }
};

int bits_for(std::size_t count) {
  int bits = 1;
  while (bits < 32 && (std::size_t(1) << bits) < count) ++bits;
  return bits;
}

// Fills start/end/values so that list L holds values[start[L] .. end[L]) in increasing segment
// order: the same result on every backend, whatever the thread order.
void build_lists(const Backend& backend, const SegmentCover& cover, std::size_t segment_count,
                 DeviceArray<std::uint32_t>& start, DeviceArray<std::uint32_t>& end,
                 DeviceArray<std::uint32_t>& values) {
  const std::size_t lists = std::size_t(cover.columns) * cover.rows;
  DeviceArray<std::uint32_t> counts(backend, segment_count), offsets(backend, segment_count);
  std::uint32_t* count_data = counts.data();
  forall(backend, segment_count,
         [=] COSIM_LAMBDA(std::size_t s) { count_data[s] = cover.count(s); });
  exclusive_scan(backend, counts.data(), offsets.data(), segment_count);
  const std::uint32_t total = reduce_sum(backend, counts.data(), segment_count);

  DeviceArray<std::uint32_t> keys(backend, total);
  values = DeviceArray<std::uint32_t>(backend, total);
  std::uint32_t* key_data = keys.data();
  std::uint32_t* value_data = values.data();
  const std::uint32_t* offset_data = offsets.data();
  forall(backend, segment_count, [=] COSIM_LAMBDA(std::size_t s) {
    std::uint32_t x0, x1, y0, y1;
    cover.range(s, x0, x1, y0, y1);
    std::uint32_t slot = offset_data[s];
    for (std::uint32_t y = y0; y <= y1; ++y)
      for (std::uint32_t x = x0; x <= x1; ++x) {
        key_data[slot] = y * cover.columns + x;
        value_data[slot] = std::uint32_t(s);
        ++slot;
      }
  });
  // Stable: within a list the segments stay in increasing order, as written above.
  sort_by_key(backend, key_data, value_data, total, bits_for(lists));

  start = DeviceArray<std::uint32_t>(backend, lists);
  end = DeviceArray<std::uint32_t>(backend, lists);
  start.set_zero();
  end.set_zero();
  std::uint32_t* start_data = start.data();
  std::uint32_t* end_data = end.data();
  forall(backend, total, [=] COSIM_LAMBDA(std::size_t i) {
    const std::uint32_t key = key_data[i];
    if (i == 0 || key_data[i - 1] != key) start_data[key] = std::uint32_t(i);
    if (i + 1 == total || key_data[i + 1] != key) end_data[key] = std::uint32_t(i + 1);
  });
}

// A cell that lists no segment has no boundary within the search radius of it: it lies wholly
// inside or wholly outside the tool, which a ray from its centre over all segments tells.
// (A free function: nvcc does not allow extended lambdas in constructors.)
void mark_inside_cells(const Backend& backend, const ToolBoundaryView& tool,
                       const SegmentGridView& grid, std::uint8_t* inside) {
  forall(backend, std::size_t(grid.cells_x) * grid.cells_y, [=] COSIM_LAMBDA(std::size_t c) {
    std::uint8_t flag = 0;
    if (grid.cell_start[c] == grid.cell_end[c]) {
      const Vec2 centre{grid.origin_x + (double(c % grid.cells_x) + 0.5) * grid.cell_size,
                        grid.origin_y + (double(c / grid.cells_x) + 0.5) * grid.cell_size};
      bool odd = false;
      for (std::size_t s = 0; s < tool.segment_count; ++s)
        if (ray_crosses(centre, tool.node(tool.node_a(s)), tool.node(tool.node_b(s)))) odd = !odd;
      flag = odd ? 1 : 0;
    }
    inside[c] = flag;
  });
}

}  // namespace

SegmentGrid::SegmentGrid(const ToolBoundary& boundary, double search_radius)
    : search_radius_(search_radius) {
  if (!(search_radius > 0) || !std::isfinite(search_radius))
    throw InputError("contact broad phase: the search radius must be positive and finite, got " +
                     with_unit(search_radius, "m"));
  const Backend& backend = boundary.backend();
  const BoundingBox& box = boundary.bounding_box();
  // A segment is listed in every cell its box grown by slightly more than the search radius
  // meets, so that round-off never drops a segment lying at the search radius.
  const double grow = search_radius * (1.0 + 1e-6);
  // Cells of the search radius, so that the near list (SegmentGridView::near) holds only the
  // particles within a few radii of the boundary; coarser where that would exceed 2,048 cells a
  // side or 2^22 in all.
  cell_size_ = search_radius;
  const double extent_x = box.max_x - box.min_x, extent_y = box.max_y - box.min_y;
  const double extent = std::max(extent_x, extent_y);
  while (extent / cell_size_ > 2048.0 ||
         (extent_x / cell_size_ + 3.0) * (extent_y / cell_size_ + 3.0) > double(1u << 22))
    cell_size_ *= 2.0;
  const double pad = grow + cell_size_;
  origin_x_ = box.min_x - pad;
  origin_y_ = box.min_y - pad;
  cells_x_ = std::uint32_t(std::ceil((box.max_x - box.min_x + 2 * pad) / cell_size_));
  cells_y_ = std::uint32_t(std::ceil((box.max_y - box.min_y + 2 * pad) / cell_size_));

  const ToolBoundaryView tool = boundary.view();
  const std::size_t segments = boundary.segment_count();
  build_lists(backend,
              SegmentCover{tool, origin_x_, origin_y_, cell_size_, grow, cells_x_, cells_y_},
              segments, cell_start_, cell_end_, cell_segments_);
  build_lists(backend, SegmentCover{tool, origin_x_, origin_y_, cell_size_, 0.0, 1u, cells_y_},
              segments, band_start_, band_end_, band_segments_);

  cell_inside_ = DeviceArray<std::uint8_t>(backend, cell_count());
  mark_inside_cells(backend, tool, view(), cell_inside_.data());
  backend.synchronize();
}

SegmentGridView SegmentGrid::view() const {
  SegmentGridView v;
  v.origin_x = origin_x_;
  v.origin_y = origin_y_;
  v.cell_size = cell_size_;
  v.cells_x = cells_x_;
  v.cells_y = cells_y_;
  v.search_radius = search_radius_;
  v.cell_start = cell_start_.data();
  v.cell_end = cell_end_.data();
  v.cell_segments = cell_segments_.data();
  v.cell_inside = cell_inside_.data();
  v.band_start = band_start_.data();
  v.band_end = band_end_.data();
  v.band_segments = band_segments_.data();
  return v;
}

}  // namespace cosim::contact
