// Error type of the simulator for runs that become unstable (maps to kExitFailure in main).
#pragma once

#include <stdexcept>

namespace aniso::sph {

/// The simulation blew up: non-finite values, particles outside the domain, a collapsed time step.
/// Frames written before it are complete and kept.
struct SimulationError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

}  // namespace aniso::sph
