// The near list: the particles that may come into a broad-phase cell that can give a contact (one
// listing a segment or inside the tool, SegmentGridView::near), a Verlet list for the contact step,
// so that a step touches only them (a few hundred of 150k) and the list is rebuilt only when the
// particles' and the tool's travel since the last build may have used up its margin.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cosim/contact/interface_accumulator.hpp"
#include "cosim/contact/segment_geometry.hpp"
#include "cosim/contact/segment_grid.hpp"
#include "cosim/core/backend.hpp"
#include "cosim/core/device_array.hpp"

namespace cosim::contact {

// What the caller guarantees about its particles, for the near list's reuse. Particle i keeps
// index i while `epoch` stays the same (change it whenever the particles are reordered, added or
// removed), and every particle stays within `displacement` [m] of where it was when `epoch` last
// changed. displacement < 0: nothing is guaranteed, and the list is rebuilt at every step.
// A particle solver gives both (the SPH solver's adapter:
// sph_solver/coupled/sph_contact_adapter.hpp).
struct ParticleMotionBound {
  std::uint64_t epoch = 0;
  double displacement = -1;  // [m]
};

class NearList {
 public:
  // tool_allowance [m] > 0: how far the tool may travel (relative to the workpiece) before the
  // list is rebuilt; it widens the list by that much around the grid.
  NearList(const Backend& backend, double tool_allowance);

  // Listed particle indices, ascending (backend memory), and their number.
  const std::uint32_t* indices() const noexcept { return indices_.data(); }
  std::size_t size() const noexcept { return size_; }
  std::vector<std::uint32_t> indices_to_host() const;

  // Whether the list built last still holds every particle that can be inside the grid now:
  // same epoch and particle count, a bound given, and 2 x bound + the tool's travel since the
  // build within the margin the list was built with.
  bool holds(std::size_t count, const ParticleMotionBound& bound, Vec2 tool_position) const;
  // The margin [m] beyond the grid that a build with this bound lists (2 x bound + allowance).
  double margin_for(const ParticleMotionBound& bound) const;

  // Statistics: builds and steps that used the list since construction (or reset_statistics).
  std::int64_t builds() const noexcept { return builds_; }
  std::int64_t steps() const noexcept { return steps_; }
  // The listed particles, mean over those steps and most at a build.
  double mean_size() const noexcept { return steps_ ? double(listed_sum_) / double(steps_) : 0.0; }
  std::size_t largest_size() const noexcept { return largest_size_; }
  void reset_statistics() {
    builds_ = steps_ = listed_sum_ = 0;
    largest_size_ = 0;
  }
  // Forces the next step to rebuild.
  void invalidate() { built_ = false; }

 private:
  friend class ContactModel;
  // Lists the particles (workpiece-frame x, y, backend memory) near the tool's contact cells
  // (SegmentGridView::near with margin_for(bound)), for the tool at tool_position; reads the count
  // back (synchronises).
  void rebuild(const SegmentGridView& grid, const double* x, const double* y, std::size_t count,
               const ParticleMotionBound& bound, Vec2 tool_position);
  // Per-slot storage of the pairs' interface terms (the ordered sum), as large as the list.
  PairRecordsView pair_records();

  Backend backend_;
  double tool_allowance_;
  DeviceArray<std::uint32_t> flags_, offsets_, indices_;
  DeviceArray<double> pair_values_;
  DeviceArray<std::int32_t> pair_thermal_segment_, pair_contact_segment_;
  std::size_t size_ = 0;
  bool built_ = false;
  std::uint64_t epoch_ = 0;
  std::size_t count_ = 0;
  double margin_ = 0, displacement_ = 0;
  Vec2 tool_position_;
  std::int64_t builds_ = 0, steps_ = 0, listed_sum_ = 0;
  std::size_t largest_size_ = 0;
};

}  // namespace cosim::contact
