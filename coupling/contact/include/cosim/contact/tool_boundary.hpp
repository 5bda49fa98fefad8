// The tool's boundary polygon on a backend: checked at the door (closed, counter-clockwise, no
// degenerate segment), with outward segment normals and vertex normals for the contact kernels.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/contact/segment_geometry.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"
#include "cosim/core/host_device.hpp"
#include "cosim/coupling/interface_data.hpp"

namespace cosim::contact {

// Plain pointers into a ToolBoundary's arrays (backend memory), to capture in loop bodies.
// Coordinates are in the tool frame: a workpiece point p is at p - tool_position there.
struct ToolBoundaryView {
  std::size_t node_count = 0;
  std::size_t segment_count = 0;
  const double* node_x = nullptr;
  const double* node_y = nullptr;
  const std::uint32_t* segment_nodes = nullptr;  // 2 per segment: a, b
  const std::uint8_t* may_contact = nullptr;
  const double* segment_normal_x = nullptr;  // outward unit normal
  const double* segment_normal_y = nullptr;
  const double* segment_length = nullptr;
  const double* node_normal_x = nullptr;  // unit average of the two segment normals at a node
  const double* node_normal_y = nullptr;

  COSIM_HD Vec2 node(std::uint32_t k) const { return {node_x[k], node_y[k]}; }
  COSIM_HD std::uint32_t node_a(std::size_t s) const { return segment_nodes[2 * s]; }
  COSIM_HD std::uint32_t node_b(std::size_t s) const { return segment_nodes[2 * s + 1]; }
  COSIM_HD Vec2 segment_normal(std::size_t s) const {
    return {segment_normal_x[s], segment_normal_y[s]};
  }
  COSIM_HD Vec2 node_normal(std::uint32_t k) const { return {node_normal_x[k], node_normal_y[k]}; }
};

// Axis-aligned bounding box, tool frame [m].
struct BoundingBox {
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
};

class ToolBoundary {
 public:
  // Checks the definition (throws cosim::InputError naming the segment or node at fault): equal
  // array sizes, node indices in range, finite coordinates, no zero-length segment, every node
  // the end of exactly one segment and the start of exactly one (closed loops), positive
  // enclosed area (counter-clockwise), no vertex where the boundary turns back on itself.
  ToolBoundary(const Backend& backend, const coupling::InterfaceDefinition& definition);

  ToolBoundaryView view() const;
  const Backend& backend() const noexcept { return backend_; }
  std::size_t node_count() const noexcept { return node_count_; }
  std::size_t segment_count() const noexcept { return segment_count_; }
  const BoundingBox& bounding_box() const noexcept { return box_; }
  double shortest_segment() const noexcept { return shortest_segment_; }
  double mean_segment() const noexcept { return mean_segment_; }
  double enclosed_area() const noexcept { return area_; }

 private:
  Backend backend_;
  std::size_t node_count_ = 0, segment_count_ = 0;
  BoundingBox box_;
  double shortest_segment_ = 0, mean_segment_ = 0, area_ = 0;
  DeviceArray<double> node_x_, node_y_;
  DeviceArray<std::uint32_t> segment_nodes_;
  DeviceArray<std::uint8_t> may_contact_;
  DeviceArray<double> segment_normal_x_, segment_normal_y_, segment_length_;
  DeviceArray<double> node_normal_x_, node_normal_y_;
};

}  // namespace cosim::contact
