#include "sph/TimeStep.h"

#include <cmath>

namespace aniso::sph {

TimeStepResult adaptiveTimeStep(const TimeStepInput& in) {
    TimeStepResult r{in.maxDt, "max"};
    const double cfl = in.cfl * in.spacing / (in.speedOfSound + in.maxSpeed);
    if (cfl < r.dt) r = {cfl, "cfl"};
    if (in.maxAccel > 0) {
        const double f = 0.25 * std::sqrt(in.spacing / in.maxAccel);
        if (f < r.dt) r = {f, "force"};
    }
    const double nu = 0.5 * in.viscosity * in.support * in.speedOfSound;
    if (nu > 0) {
        const double v = 0.125 * in.spacing * in.spacing / nu;
        if (v < r.dt) r = {v, "viscosity"};
    }
    return r;
}

}  // namespace aniso::sph
