#include "sph/WcsphSolver.h"

#include "sph/SphErrors.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cstdint>
#include <sstream>
#include <string>

// The end of a step (step 5 of WcsphSolver.h): blow-ups are errors naming the particle or body,
// the time and the likely cure; a particle just outside the container is put back (last resort).

namespace aniso::sph {

namespace {

std::string vecStr(const Vec3d& v) {
    std::ostringstream o;
    o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
    return o.str();
}

}  // namespace

void WcsphSolver::checkAndClamp() {
    const Box& c = mScene.container;
    const double margin = mH;
    const std::size_t n = mX.size();
    struct Acc {
        std::size_t clamped = 0;
        std::size_t bad = SIZE_MAX;
        int kind = 0;  // 1 non-finite, 2 outside
    };
    const Acc acc = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 4096), Acc(),
        [&](const tbb::blocked_range<std::size_t>& rg, Acc a) {
            for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
                Vec3d& x = mX[i];
                Vec3d& v = mV[i];
                if (!x.allFinite() || !v.allFinite()) {
                    if (i < a.bad) { a.bad = i; a.kind = 1; }
                    continue;
                }
                if ((x.array() < c.min.array() - margin).any() || (x.array() > c.max.array() + margin).any()) {
                    if (i < a.bad) { a.bad = i; a.kind = 2; }
                    continue;
                }
                bool clamped = false;
                for (int k = 0; k < 3; ++k) {
                    if (x[k] < c.min[k]) { x[k] = c.min[k] + 0.25 * mR; v[k] = std::max(v[k], 0.0); clamped = true; }
                    if (x[k] > c.max[k]) { x[k] = c.max[k] - 0.25 * mR; v[k] = std::min(v[k], 0.0); clamped = true; }
                }
                a.clamped += clamped;
            }
            return a;
        },
        [](Acc a, Acc b) {
            Acc r;
            r.clamped = a.clamped + b.clamped;
            if (a.bad <= b.bad) { r.bad = a.bad; r.kind = a.kind; }
            else { r.bad = b.bad; r.kind = b.kind; }
            return r;
        });
    if (acc.kind == 1)
        throw SimulationError("simulation blew up at t = " + std::to_string(mTime) + " s: particle id " +
                              std::to_string(mId[acc.bad]) + " has a non-finite position or velocity");
    if (acc.kind == 2)
        throw SimulationError("simulation blew up at t = " + std::to_string(mTime) + " s: particle id " +
                              std::to_string(mId[acc.bad]) + " left the domain at " + vecStr(mX[acc.bad]) +
                              " with speed " + std::to_string(mV[acc.bad].norm()) +
                              " m/s (try a larger speed_of_sound or a smaller cfl)");
    if (mStats.maxSpeed > 2 * mScene.speedOfSound)
        throw SimulationError("simulation blew up at t = " + std::to_string(mTime) + " s: particle speed " +
                              std::to_string(mStats.maxSpeed) + " m/s exceeds twice the speed of sound (" +
                              std::to_string(mScene.speedOfSound) + " m/s); raise speed_of_sound");
    mStats.clamped = acc.clamped;
    for (std::size_t bi = 0; bi < mBodies.size(); ++bi) {
        const RigidBody& b = mBodies[bi];
        if (!b.position.allFinite() || !b.velocity.allFinite() || !b.omega.allFinite())
            throw SimulationError("simulation blew up at t = " + std::to_string(mTime) + " s: rigid body " +
                                  std::to_string(bi) + " has a non-finite state");
        if ((b.position.array() < c.min.array() - margin).any() || (b.position.array() > c.max.array() + margin).any())
            throw SimulationError("simulation blew up at t = " + std::to_string(mTime) + " s: rigid body " +
                                  std::to_string(bi) + " left the container at " + vecStr(b.position));
    }
}

}  // namespace aniso::sph
