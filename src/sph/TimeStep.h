// Adaptive time step of weakly compressible SPH (Becker & Teschner 2007, Monaghan 1992).
#pragma once

namespace aniso::sph {

struct TimeStepInput {
    double spacing = 0;       ///< rest spacing d = 2r, metres
    double support = 0;       ///< kernel support h, metres
    double speedOfSound = 0;  ///< c, m/s
    double viscosity = 0;     ///< alpha
    double cfl = 0.4;
    double maxDt = 0.005;     ///< seconds
    double maxSpeed = 0;      ///< max |v| over fluid particles, m/s
    double maxAccel = 0;      ///< max |a| over fluid particles, m/s^2
};

struct TimeStepResult {
    double dt = 0;
    const char* limitedBy = "";  ///< "cfl", "force", "viscosity" or "max"
};

/// dt = min( cfl d / (c + vmax),                 -- sound/CFL condition
///           0.25 sqrt(d / amax),                -- force condition
///           0.125 d^2 / nu, nu = alpha h c / 2, -- viscous diffusion condition
///           maxDt ).
TimeStepResult adaptiveTimeStep(const TimeStepInput& in);

}  // namespace aniso::sph
