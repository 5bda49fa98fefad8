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

  // Whether q (tool frame) lies in the grid grown by margin >= 0 [m] on every side; true
  // wherever cell_of is (the same cell coordinates, compared with wider bounds).
  COSIM_HD bool near(Vec2 q, double margin) const {
    const double fx = (q.x - origin_x) / cell_size;
    const double fy = (q.y - origin_y) / cell_size;
    const double m = margin / cell_size;
    return fx >= -m && fx < double(cells_x) + m && fy >= -m && fy < double(cells_y) + m;
  }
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
