// The contact a solver's owner runs inside the solver's own loops (Solver::set_loop_contact): what
// the solver needs of each step's contact. The contact itself is the owner's: its kernels,
// compiled with the solver's loop templates by the owner (sph_solver/coupled/loop_contact.cpp),
// read `body`; the solver knows no contact law.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cosim/core/backend.hpp"

namespace cosim::sph {

namespace detail {
struct LoopContactKernels;  // sph_solver/src/loop_contact_kernels.hpp
}

// One step's contact as the solver's loops see it; active false: no contact this step.
struct LoopContactStep {
  bool active = false;
  const std::uint32_t* listed = nullptr;   // per particle: nonzero where the contact visits it
  const std::uint32_t* indices = nullptr;  // the particles it visits, `size` of them
  std::size_t size = 0;
  // The owner's finish will not change the loads the contact adds: the solver may use them in
  // the contact's own pass beside the force loop instead of after the finish.
  bool loads_final = false;
  const void* body = nullptr;  // the owner's step: read by its kernels only
  // What the contact must be ordered after (work that still reads what it rewrites), on the
  // solver's stream (order) or on the side stream it runs on (order_on); null: nothing.
  const void* pending = nullptr;
  void (*order)(const void* pending) = nullptr;
  void (*order_on)(const void* pending, const Backend& side) = nullptr;
};

}  // namespace cosim::sph
