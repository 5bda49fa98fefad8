// The SPH solver's loops compiled with the contact library's per-particle contact (the kernels
// of a loop contact, LoopContactKernels) for each loop variant, and the hook that hands the
// contact's step to the solver.
#include "loop_contact.hpp"

#include <algorithm>
#include <memory>
#include <string>

#include "cosim/core/forall_lanes.hpp"
#include "force_loop.hpp"
#include "loop_contact_kernels.hpp"
#include "position_loop.hpp"

namespace cosim::contact {

// Loop A's contact (found by argument-dependent lookup from sph's position_loop): for a listed
// particle, particle_contact at its new position with all lanes of its group.
template <class Real>
COSIM_HD inline void loop_contact(const LoopContact& contact, std::size_t i, Real x, Real y,
                                  Real temperature, const sph::PackedParticle<Real>& pi,
                                  const Lanes& lanes) {
  if (!contact.active || !contact.listed[i]) return;  // the same i on every lane of the group
  const ParticleFromValues particle{double(lanes.from_leader(x)),
                                    double(lanes.from_leader(y)),
                                    double(pi.vx),
                                    double(pi.vy),
                                    double(pi.mass),
                                    double(lanes.from_leader(temperature))};
  particle_contact(contact.inputs, contact.slot[i], i, particle, lanes);
}

}  // namespace cosim::contact

namespace cosim::sph::detail {
namespace {

const contact::LoopContact& contact_of(const void* body) {
  return *static_cast<const contact::LoopContact*>(body);
}

template <class Variant>
void position_loop_with_contact(const Backend& backend, Parameters<double> prm, Fields<double> f,
                                NeighbourLists lists, PackedRecords<double> in,
                                PackedRecords<double> out, double* speed2, double* displacement2,
                                unsigned long long* failure, std::size_t n, double dt,
                                unsigned lanes, const void* body) {
  position_loop<Variant, double, contact::LoopContact>(backend, prm, f, lists, in, out, speed2,
                                                       displacement2, failure, n, dt, lanes,
                                                       contact_of(body));
}

// The contact beside loop B (LoopContactPlacement::beside_force_loop), on the side stream:
// particle_contact for each listed particle with the values loop A left in its records (loop B
// only reads them; it writes the other records and the state arrays, which the contact does not
// read), adding to the contact's load arrays (loop B does not read them either).
void contact_beside_force_loop(const Backend& side, const void* body,
                               const PackedRecords<double> after_positions) {
  const contact::LoopContact contact = contact_of(body);
  forall_lanes(side, contact.size, contact.lanes, [=] COSIM_LAMBDA(std::size_t k, Lanes lanes) {
    const std::size_t i = contact.indices[k];
    const PackedParticle<double> p = after_positions.load(i);
    const contact::ParticleFromValues particle{p.x, p.y, p.vx, p.vy, p.mass, p.temperature};
    contact::particle_contact(contact.inputs, k, i, particle, lanes);
  });
}

// The contact beside loop B with the listed particles' loop B update in the same pass (the
// contact's loads final at the contact, LoopContactStep::loads_final; loop B skips these
// particles): a group of max(contact lanes, loop B's) per listed particle does particle_contact
// with all its lanes, then loop B's update with its first lanes_per_particle (Lanes::first: loop
// B's sums to the bit), the loads added and zeroed as loop B adds a hook's. No pass after loop B.
template <class Variant>
void contact_and_force_loop_update(const Backend& side, const Parameters<double> prm,
                                   Fields<double> f, const NeighbourLists lists,
                                   const PackedRecords<double> in, const PackedRecords<double> out,
                                   const void* body, double* load_x, double* load_y,
                                   double* load_heat, unsigned long long* failure, double dt,
                                   unsigned lanes_per_particle) {
  const contact::LoopContact contact = contact_of(body);
  const unsigned group = std::max(contact.lanes, lanes_per_particle);
  forall_lanes(side, contact.size, group, [=] COSIM_LAMBDA(std::size_t k, Lanes lanes) {
    const std::size_t i = contact.indices[k];
    const PackedParticle<double> p = in.load(i);
    const contact::ParticleFromValues particle{p.x, p.y, p.vx, p.vy, p.mass, p.temperature};
    contact::particle_contact(contact.inputs, k, i, particle, lanes);
    if (lanes.rank >= lanes_per_particle) return;
    force_loop_update<Variant>(prm, f, lists, in, out, load_x, load_y, load_heat, failure, i, dt,
                               dt, lanes.first(lanes_per_particle));
  });
}

template <class Variant>
const LoopContactKernels kernels{&position_loop_with_contact<Variant>,
                                 &contact_and_force_loop_update<Variant>,
                                 &contact_beside_force_loop};

// The kernels for numerics.loop_variant (as the solver's own loops: select_loops).
const LoopContactKernels& kernels_for(const std::string& variant) {
  return with_loop_variant(
      variant, [](auto v) -> const LoopContactKernels& { return kernels<decltype(v)>; });
}

}  // namespace
}  // namespace cosim::sph::detail

namespace cosim::sph::coupled {

Solver<double>::LoopContactHook loop_contact_hook(LoopContactPlan plan) {
  Solver<double>::LoopContactHook hook;
  // The contact's step, kept for the kernels of the step it plans (they read it by pointer).
  auto kept = std::make_shared<contact::LoopContact>();
  hook.plan = [plan = std::move(plan), kept](const ParticleView<double>& view,
                                             const ExternalLoads<double>& loads, double time,
                                             double dt) {
    *kept = plan(view, loads, time, dt);
    const contact::LoopContact& c = *kept;
    LoopContactStep step;
    step.active = c.active;
    step.listed = c.listed;
    step.indices = c.indices;
    step.size = c.size;
    step.loads_final = c.loads_final;
    step.body = kept.get();
    if (c.sums) {  // the accumulator's ordered sums still read the pair records it rewrites
      step.pending = c.sums;
      step.order = [](const void* sums) {
        static_cast<const contact::InterfaceAccumulator*>(sums)->join();
      };
      step.order_on = [](const void* sums, const Backend& side) {
        static_cast<const contact::InterfaceAccumulator*>(sums)->join_into(side);
      };
    }
    return step;
  };
  hook.kernels = [](const std::string& variant) -> const detail::LoopContactKernels& {
    return detail::kernels_for(variant);
  };
  return hook;
}

}  // namespace cosim::sph::coupled
