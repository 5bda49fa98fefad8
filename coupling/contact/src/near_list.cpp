// Builds the near list on the backend: a flag per particle (inside the grid grown by the margin),
// an exclusive scan for the slots, the count to the host (the build's one synchronisation), and
// the listed indices written in ascending order (the same list on every backend).
#include "cosim/contact/near_list.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cosim/contact/contact_model.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/forall.hpp"
#include "cosim/core/memory.hpp"
#include "cosim/core/primitives.hpp"
#include "cosim/core/units.hpp"

namespace cosim::contact {

namespace {

// Relative slack on the reuse test, far above the rounding of positions and cell coordinates.
constexpr double reuse_slack = 1e-9;

// Free functions: nvcc refuses extended lambdas in constructors and in functions whose address
// cannot be taken.
void flag_near(const Backend& backend, const SegmentGridView& grid, const double* x,
               const double* y, std::size_t count, Vec2 tool_position, double margin,
               std::uint32_t* flags) {
  forall(backend, count, [=] COSIM_LAMBDA(std::size_t i) {
    flags[i] = grid.near(Vec2{x[i], y[i]} - tool_position, margin) ? 1u : 0u;
  });
}

void write_listed(const Backend& backend, std::size_t count, const std::uint32_t* flags,
                  const std::uint32_t* offsets, std::uint32_t* indices) {
  forall(backend, count, [=] COSIM_LAMBDA(std::size_t i) {
    if (flags[i]) indices[offsets[i]] = std::uint32_t(i);
  });
}

}  // namespace

NearList::NearList(const Backend& backend, double tool_allowance)
    : backend_(backend), tool_allowance_(tool_allowance) {
  if (!(tool_allowance > 0) || !std::isfinite(tool_allowance))
    throw InputError("contact near list: the tool allowance must be positive and finite, got " +
                     with_unit(tool_allowance, "m"));
}

std::vector<std::uint32_t> NearList::indices_to_host() const {
  std::vector<std::uint32_t> out(size_);
  if (size_ > 0)
    copy_bytes(out.data(), MemorySpace::host, indices_.data(), memory_space(backend_),
               size_ * sizeof(std::uint32_t), backend_);
  return out;
}

double NearList::margin_for(const ParticleMotionBound& bound) const {
  return 2.0 * std::max(bound.displacement, 0.0) + tool_allowance_;
}

bool NearList::holds(std::size_t count, const ParticleMotionBound& bound,
                     Vec2 tool_position) const {
  if (!built_ || bound.displacement < 0 || bound.epoch != epoch_ || count != count_) return false;
  // A particle not listed was at least margin_ outside the grid (tool frame) at the build. Since
  // then it moved at most 2 x bound (both places within bound of where it was when the epoch
  // began), and the tool by |tool_position - tool_position_|.
  const double travel =
      2.0 * std::max(bound.displacement, displacement_) + norm(tool_position - tool_position_);
  return travel <= margin_ * (1.0 - reuse_slack);
}

PairRecordsView NearList::pair_records() {
  if (pair_thermal_segment_.size() < size_) {
    pair_values_ = DeviceArray<double>(backend_, interface_term_count * size_);
    pair_thermal_segment_ = DeviceArray<std::int32_t>(backend_, size_);
    pair_contact_segment_ = DeviceArray<std::int32_t>(backend_, size_);
  }
  PairRecordsView v;
  v.capacity = pair_thermal_segment_.size();
  v.values = pair_values_.data();
  v.thermal_segment = pair_thermal_segment_.data();
  v.contact_segment = pair_contact_segment_.data();
  return v;
}

void NearList::rebuild(const SegmentGridView& grid, const double* x, const double* y,
                       std::size_t count, const ParticleMotionBound& bound, Vec2 tool_position) {
  if (flags_.size() < count) {
    flags_ = DeviceArray<std::uint32_t>(backend_, count);
    offsets_ = DeviceArray<std::uint32_t>(backend_, count);
    indices_ = DeviceArray<std::uint32_t>(backend_, count);
  }
  margin_ = margin_for(bound);
  size_ = 0;
  if (count > 0) {
    flag_near(backend_, grid, x, y, count, tool_position, margin_, flags_.data());
    exclusive_scan(backend_, flags_.data(), offsets_.data(), count);
    std::uint32_t last[2] = {0, 0};
    copy_bytes(&last[0], MemorySpace::host, offsets_.data() + count - 1, memory_space(backend_),
               sizeof(std::uint32_t), backend_);
    copy_bytes(&last[1], MemorySpace::host, flags_.data() + count - 1, memory_space(backend_),
               sizeof(std::uint32_t), backend_);
    size_ = std::size_t(last[0]) + last[1];
    write_listed(backend_, count, flags_.data(), offsets_.data(), indices_.data());
  }
  built_ = true;
  epoch_ = bound.epoch;
  displacement_ = std::max(bound.displacement, 0.0);
  count_ = count;
  tool_position_ = tool_position;
  builds_ += 1;
  largest_size_ = std::max(largest_size_, size_);
}

}  // namespace cosim::contact
