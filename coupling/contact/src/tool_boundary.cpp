// Checks a tool boundary definition at the door and uploads it with its segment and vertex normals.
#include "cosim/contact/tool_boundary.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cosim/core/errors.hpp"
#include "cosim/core/units.hpp"

namespace cosim::contact {

namespace {

[[noreturn]] void reject(const std::string& what) {
  throw InputError("tool boundary definition: " + what);
}

}  // namespace

ToolBoundary::ToolBoundary(const Backend& backend, const coupling::InterfaceDefinition& definition)
    : backend_(backend) {
  const auto& d = definition;
  node_count_ = d.node_count();
  segment_count_ = d.segment_count();
  if (d.node_x.size() != node_count_ || d.node_y.size() != node_count_)
    reject("node_ids, node_x and node_y differ in length (" + std::to_string(d.node_ids.size()) +
           ", " + std::to_string(d.node_x.size()) + ", " + std::to_string(d.node_y.size()) + ")");
  if (d.segment_nodes.size() % 2 != 0)
    reject("segment_nodes has an odd length " + std::to_string(d.segment_nodes.size()));
  if (segment_count_ < 3) reject("fewer than 3 segments (" + std::to_string(segment_count_) + ")");
  if (d.segment_may_contact.size() != segment_count_)
    reject("segment_may_contact has " + std::to_string(d.segment_may_contact.size()) +
           " entries for " + std::to_string(segment_count_) + " segments");
  for (std::size_t k = 0; k < node_count_; ++k)
    if (!std::isfinite(d.node_x[k]) || !std::isfinite(d.node_y[k]))
      reject("node " + std::to_string(k) + " has a non-finite coordinate");

  // Closed loops: every node ends exactly one segment and starts exactly one.
  std::vector<int> incoming(node_count_, -1), outgoing(node_count_, -1);
  std::vector<double> normal_x(segment_count_), normal_y(segment_count_), length(segment_count_);
  double area_twice = 0, total_length = 0;
  shortest_segment_ = INFINITY;
  for (std::size_t s = 0; s < segment_count_; ++s) {
    const std::uint32_t a = d.segment_nodes[2 * s], b = d.segment_nodes[2 * s + 1];
    const std::string name = "segment " + std::to_string(s);
    if (a >= node_count_ || b >= node_count_)
      reject(name + " refers to node " + std::to_string(std::max(a, b)) + " of " +
             std::to_string(node_count_));
    if (outgoing[a] >= 0)
      reject(name + " starts at node " + std::to_string(a) + ", which segment " +
             std::to_string(outgoing[a]) + " already starts at (boundary not a simple loop)");
    if (incoming[b] >= 0)
      reject(name + " ends at node " + std::to_string(b) + ", which segment " +
             std::to_string(incoming[b]) + " already ends at (boundary not a simple loop)");
    outgoing[a] = int(s);
    incoming[b] = int(s);
    const Vec2 pa{d.node_x[a], d.node_y[a]}, pb{d.node_x[b], d.node_y[b]};
    length[s] = norm(pb - pa);
    if (!(length[s] > 0))
      reject(name + " has zero length (nodes " + std::to_string(a) + ", " + std::to_string(b) +
             ")");
    const Vec2 n = outward_normal(pa, pb);
    normal_x[s] = n.x;
    normal_y[s] = n.y;
    area_twice += cross(pa, pb);
    total_length += length[s];
    shortest_segment_ = std::min(shortest_segment_, length[s]);
  }
  std::vector<double> node_normal_x(node_count_, 0), node_normal_y(node_count_, 0);
  for (std::size_t k = 0; k < node_count_; ++k) {
    if (incoming[k] < 0 || outgoing[k] < 0)
      reject("node " + std::to_string(k) + " is the " + (incoming[k] < 0 ? "end" : "start") +
             " of no segment: the boundary must be closed");
    const int s_in = incoming[k], s_out = outgoing[k];
    const double sx = normal_x[s_in] + normal_x[s_out], sy = normal_y[s_in] + normal_y[s_out];
    const double sn = std::hypot(sx, sy);
    if (sn < 1e-6)
      reject("the boundary turns back on itself at node " + std::to_string(k) + " (segments " +
             std::to_string(s_in) + " and " + std::to_string(s_out) + ")");
    node_normal_x[k] = sx / sn;
    node_normal_y[k] = sy / sn;
  }
  area_ = 0.5 * area_twice;
  if (!(area_ > 0))
    reject("the enclosed area is " + with_unit(area_, "m2") +
           ": segments must run counter-clockwise (tool interior on their left)");
  mean_segment_ = total_length / double(segment_count_);

  box_ = {INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (std::size_t k = 0; k < node_count_; ++k) {
    box_.min_x = std::min(box_.min_x, d.node_x[k]);
    box_.min_y = std::min(box_.min_y, d.node_y[k]);
    box_.max_x = std::max(box_.max_x, d.node_x[k]);
    box_.max_y = std::max(box_.max_y, d.node_y[k]);
  }

  node_x_ = DeviceArray<double>(backend, std::span<const double>(d.node_x));
  node_y_ = DeviceArray<double>(backend, std::span<const double>(d.node_y));
  segment_nodes_ =
      DeviceArray<std::uint32_t>(backend, std::span<const std::uint32_t>(d.segment_nodes));
  may_contact_ =
      DeviceArray<std::uint8_t>(backend, std::span<const std::uint8_t>(d.segment_may_contact));
  segment_normal_x_ = DeviceArray<double>(backend, std::span<const double>(normal_x));
  segment_normal_y_ = DeviceArray<double>(backend, std::span<const double>(normal_y));
  segment_length_ = DeviceArray<double>(backend, std::span<const double>(length));
  node_normal_x_ = DeviceArray<double>(backend, std::span<const double>(node_normal_x));
  node_normal_y_ = DeviceArray<double>(backend, std::span<const double>(node_normal_y));
}

ToolBoundaryView ToolBoundary::view() const {
  ToolBoundaryView v;
  v.node_count = node_count_;
  v.segment_count = segment_count_;
  v.node_x = node_x_.data();
  v.node_y = node_y_.data();
  v.segment_nodes = segment_nodes_.data();
  v.may_contact = may_contact_.data();
  v.segment_normal_x = segment_normal_x_.data();
  v.segment_normal_y = segment_normal_y_.data();
  v.segment_length = segment_length_.data();
  v.node_normal_x = node_normal_x_.data();
  v.node_normal_y = node_normal_y_.data();
  return v;
}

}  // namespace cosim::contact
