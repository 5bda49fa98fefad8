// A standalone SPH run: steps the solver to the scene's end time and writes the output contract
// (summary.json, probes.csv, energy.csv, particles.pvd with .vtu frames) into one folder.
#pragma once

#include <cstdint>
#include <string>

#include "cosim/core/backend.hpp"
#include "cosim/sph/config.hpp"

namespace cosim::sph {

// Returns the exit code (0); a NumericalError is rethrown after the last good state, the
// energies and the summary (status "numerical_failure") are written.
int run_standalone(const Config& config, const Backend& backend, const std::string& out_dir,
                   std::uint64_t scene_hash);

}  // namespace cosim::sph
