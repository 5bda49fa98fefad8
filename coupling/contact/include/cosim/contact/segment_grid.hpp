// The broad phase: a uniform grid over the tool boundary in the tool frame, built on the backend,
// listing for each cell the segments within the search radius of it, and for each row of cells
// (a band in y) the segments that a ray along +x from that row can cross.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/contact/segment_geometry.hpp"
#include "cosim/contact/tool_boundary.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/host_device.hpp"

namespace cosim::contact {

struct SegmentGridView {
  double origin_x = 0, origin_y = 0;  // [m] lower-left corner of cell (0, 0), tool frame
  double cell_size = 0;               // [m]
  std::uint32_t cells_x = 0, cells_y = 0;
  double search_radius = 0;  // [m] a cell lists every segment closer than this to any of its points
  const std::uint32_t* cell_start = nullptr;  // cell c lists cell_segments[cell_start[c] ..
  const std::uint32_t* cell_end = nullptr;    //   cell_end[c]), in increasing segment order
  const std::uint32_t* cell_segments = nullptr;
  const std::uint8_t* cell_inside = nullptr;  // for a cell that lists no segment: 1 inside the tool
  const std::uint32_t* band_start = nullptr;  // row r: band_segments[band_start[r] .. band_end[r])
  const std::uint32_t* band_end = nullptr;    //   are the segments whose y-range meets the row
  const std::uint32_t* band_segments = nullptr;

  // The cell holding q (tool frame); false when q lies outside the grid (then no segment is
  // within the search radius and q is outside the tool). NaN coordinates are outside.
  COSIM_HD bool cell_of(Vec2 q, std::uint32_t& cx, std::uint32_t& cy) const {
    const double fx = (q.x - origin_x) / cell_size;
    const double fy = (q.y - origin_y) / cell_size;
    if (!(fx >= 0.0 && fx < double(cells_x) && fy >= 0.0 && fy < double(cells_y))) return false;
    cx = std::uint32_t(fx);
    cy = std::uint32_t(fy);
    return true;
  }

  // Whether a cell within margin >= 0 [m] of q (tool frame, along each axis) can give a point a
  // contact: one that lists a segment or lies inside the tool. Where not, q stays, while it moves
  // less than margin, in cells (or off the grid) where find_contact finds nothing. A box of more
  // than near_box_cells cells answers true without looking. NaN coordinates are not near.
  COSIM_HD bool near(Vec2 q, double margin) const {
    const double x0 = (q.x - margin - origin_x) / cell_size,
                 x1 = (q.x + margin - origin_x) / cell_size;
    const double y0 = (q.y - margin - origin_y) / cell_size,
                 y1 = (q.y + margin - origin_y) / cell_size;
    if (!(x1 >= 0.0 && x0 < double(cells_x) && y1 >= 0.0 && y0 < double(cells_y))) return false;
    const std::uint32_t cx0 = x0 > 0.0 ? std::uint32_t(x0) : 0u;
    const std::uint32_t cy0 = y0 > 0.0 ? std::uint32_t(y0) : 0u;
    const std::uint32_t cx1 = x1 < double(cells_x) ? std::uint32_t(x1) : cells_x - 1;
    const std::uint32_t cy1 = y1 < double(cells_y) ? std::uint32_t(y1) : cells_y - 1;
    if (double(cx1 - cx0 + 1) * double(cy1 - cy0 + 1) > double(near_box_cells)) return true;
    for (std::uint32_t cy = cy0; cy <= cy1; ++cy)
      for (std::uint32_t cx = cx0; cx <= cx1; ++cx) {
        const std::uint32_t c = cy * cells_x + cx;
        if (cell_start[c] != cell_end[c] || cell_inside[c]) return true;
      }
    return false;
  }
  static constexpr std::uint32_t near_box_cells = 64;
};

class SegmentGrid {
 public:
  // Builds the grid on the boundary's backend. search_radius > 0 [m]: the largest distance at
  // which a particle must see a segment (the thermal contact distance, or more).
  SegmentGrid(const ToolBoundary& boundary, double search_radius);

  SegmentGridView view() const;
  std::size_t cell_count() const noexcept { return std::size_t(cells_x_) * cells_y_; }
  std::size_t listed_pairs() const noexcept { return cell_segments_.size(); }

 private:
  double origin_x_ = 0, origin_y_ = 0, cell_size_ = 0, search_radius_ = 0;
  std::uint32_t cells_x_ = 0, cells_y_ = 0;
  DeviceArray<std::uint32_t> cell_start_, cell_end_, cell_segments_;
  DeviceArray<std::uint8_t> cell_inside_;
  DeviceArray<std::uint32_t> band_start_, band_end_, band_segments_;
};

}  // namespace cosim::contact
