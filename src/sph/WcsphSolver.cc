#include "sph/WcsphSolver.h"

#include "core/Errors.h"
#include "sph/BoundaryParticles.h"
#include "sph/SphErrors.h"
#include "sph/NeighbourLists.h"
#include "sph/TimeStep.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace aniso::sph {

namespace {

bool insideAny(const Vec3d& x, const std::vector<Box>& boxes, double margin) {
    for (const Box& b : boxes)
        if ((x.array() > b.min.array() - margin).all() && (x.array() < b.max.array() + margin).all()) return true;
    return false;
}

}  // namespace

WcsphSolver::WcsphSolver(const SceneConfig& scene, SolverOptions options) : mScene(scene), mOptions(options) {
    validateScene(mScene);
    mR = mScene.particleRadius;
    mD = 2 * mR;
    mH = 4 * mR;
    mSkin = mOptions.skin * mH;
    mKernel = CubicKernel(mH);
    const double rho0 = mScene.restDensity;
    mB = rho0 * mScene.speedOfSound * mScene.speedOfSound / mScene.gamma;

    // Particle mass: the rest lattice (spacing d) sums to exactly rho0.
    double latticeSum = 0;
    for (int k = -3; k <= 3; ++k)
        for (int j = -3; j <= 3; ++j)
            for (int i = -3; i <= 3; ++i) latticeSum += mKernel.W(mD * std::sqrt(double(i * i + j * j + k * k)));
    mMass = rho0 / latticeSum;

    // Fluid particles (not inside obstacles or rigid bodies).
    std::vector<Box> solids = mScene.obstacles;
    for (const auto& rb : mScene.rigid) solids.push_back(rb.box);
    for (const Box& fb : mScene.fluid)
        for (const Vec3d& x : sampleFluidBox(fb, mR))
            if (!insideAny(x, solids, mR)) mX.push_back(x);
    if (mX.empty()) throw InputError(mScene.path + ": fluid: no fluid particle remains at particle_radius " + std::to_string(mR));
    if (mX.size() > 0xffffffffull / 2) throw InputError(mScene.path + ": fluid: too many particles");
    mV.assign(mX.size(), Vec3d::Zero());
    mA.assign(mX.size(), Vec3d::Zero());
    mId.resize(mX.size());
    for (std::size_t i = 0; i < mId.size(); ++i) mId[i] = std::int64_t(i);

    // Static boundary: container walls (two layers, h = 2 d) and obstacles.
    mBx = sampleContainerWalls(mScene.container, mR, 2);
    for (const Box& ob : mScene.obstacles) {
        const auto p = sampleSolidBox(ob, mR, 2);
        mBx.insert(mBx.end(), p.begin(), p.end());
    }
    const std::vector<double> vol = akinciVolumes(mBx, mKernel);
    mBpsi.resize(vol.size());
    for (std::size_t b = 0; b < vol.size(); ++b) mBpsi[b] = rho0 * vol[b];
    mStaticGrid = NeighbourGrid(mBx, mH + mSkin);  // cell >= the largest query radius

    // Rigid bodies.
    mBodyStart.push_back(0);
    for (const auto& rc : mScene.rigid) {
        mBodies.push_back(makeRigidBox(rc, mR, rho0));
        const RigidBody& b = mBodies.back();
        for (std::size_t k = 0; k < b.localParticles.size(); ++k) {
            mRpsi.push_back(b.psi[k]);
            mRbody.push_back(std::uint32_t(mBodies.size() - 1));
        }
        mBodyStart.push_back(std::uint32_t(mRpsi.size()));
    }
    mRx.resize(mRpsi.size());
    mRv.resize(mRpsi.size());
    // Contact springs: period of 20 CFL steps.
    const double dtCfl = mScene.cfl * mD / mScene.speedOfSound;
    const double omega = 2 * M_PI / (20 * dtCfl);
    mContactK = omega * omega;
}

void WcsphSolver::buildNeighbours() {
    const double reach = mH + mSkin;
    try {
        mFluidGrid = NeighbourGrid(mX, reach);
    } catch (const std::invalid_argument& e) {
        throw SimulationError(std::string("simulation blew up at t = ") + std::to_string(mTime) + " s: " + e.what());
    }
    if (!mRx.empty()) mRigidGrid = NeighbourGrid(mRx, reach);
    const StaticBoundaryRegion region{mScene.container, mScene.obstacles, reach};
    buildNeighbourLists(mX, mFluidGrid, mStaticGrid, std::uint32_t(mBx.size()), region,
                        mRx.empty() ? nullptr : &mRigidGrid, mRx.size(), reach, mLists);
    mXBuild = mX;
    mRxBuild = mRx;
    mListsValid = true;
}

void WcsphSolver::updateDensities() {
    updateRigidParticles();
    buildNeighbours();
    computeDensityPressure();
    mListsValid = false;  // the next step rebuilds, whether or not a frame was written
}

StepStats WcsphSolver::step(double tTarget) {
    // 1. Z-order re-sort.
    if (mOptions.resortInterval > 0 && mSteps % mOptions.resortInterval == 0) {
        resort();
        mListsValid = false;
    }
    // 2. Neighbour lists: reuse while no particle moved more than half the skin since they were built.
    updateRigidParticles();
    if (!mListsValid || 2 * maxDisplacementSinceBuild() > mSkin) {
        buildNeighbours();
        ++mRebuilds;
    }
    // 3.-4. Density and pressure; accelerations; the fluid's forces on the rigid bodies.
    computeDensityPressure();
    computeAccelerations();
    std::vector<Vec3d> bodyForce, bodyTorque;
    if (!mBodies.empty()) {
        if (mBodies.size() > 1) mContactGrid = NeighbourGrid(mRx, 2 * mR);
        computeRigidForces(bodyForce, bodyTorque);
    }

    // 5. The time step from the current velocities and accelerations, symplectic Euler, checks.
    const PlannedStep plan = planStep(tTarget);
    integrate(plan.dt, bodyForce, bodyTorque);
    mStats = StepStats{};
    mStats.dt = plan.dt;
    mStats.limitedBy = plan.lands ? "frame" : plan.limitedBy;
    mStats.maxSpeed = plan.maxSpeed;
    checkAndClamp();
    mTime = plan.lands ? tTarget : mTime + plan.dt;
    ++mSteps;
    return mStats;
}

WcsphSolver::PlannedStep WcsphSolver::planStep(double tTarget) const {
    struct VA { double v2 = 0, a2 = 0; };
    const std::size_t n = mX.size();
    const VA va = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 4096), VA(),
        [&](const tbb::blocked_range<std::size_t>& rg, VA acc) {
            for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
                acc.v2 = std::max(acc.v2, mV[i].squaredNorm());
                acc.a2 = std::max(acc.a2, mA[i].squaredNorm());
            }
            return acc;
        },
        [](VA x, VA y) { return VA{std::max(x.v2, y.v2), std::max(x.a2, y.a2)}; });
    double vmax = std::sqrt(va.v2);
    for (const Vec3d& v : mRv) vmax = std::max(vmax, v.norm());
    if (!std::isfinite(vmax) || !std::isfinite(va.a2))
        throw SimulationError("simulation blew up at t = " + std::to_string(mTime) + " s: non-finite velocity or acceleration");
    TimeStepInput in;
    in.spacing = mD;
    in.support = mH;
    in.speedOfSound = mScene.speedOfSound;
    in.viscosity = mScene.viscosity;
    in.cfl = mScene.cfl;
    in.maxDt = mScene.maxTimeStep;
    in.maxSpeed = vmax;
    in.maxAccel = std::sqrt(va.a2);
    const TimeStepResult ts = adaptiveTimeStep(in);
    const double dtFloor = 1e-6 * mScene.cfl * mD / mScene.speedOfSound;
    if (ts.dt < dtFloor) {
        std::ostringstream o;
        o << "simulation blew up at t = " << mTime << " s: time step collapsed to " << ts.dt << " s (limited by "
          << ts.limitedBy << ", max speed " << vmax << " m/s, max acceleration " << in.maxAccel << " m/s^2)";
        throw SimulationError(o.str());
    }
    const double remaining = tTarget - mTime;
    double dt = ts.dt;
    bool lands = false;
    if (remaining <= dt) {
        dt = remaining;
        lands = true;
    } else if (remaining < 2 * dt) {
        dt = 0.5 * remaining;
    }
    return PlannedStep{dt, lands, ts.limitedBy, vmax};
}

void WcsphSolver::integrate(double dt, const std::vector<Vec3d>& bodyForce, const std::vector<Vec3d>& bodyTorque) {
    const std::size_t n = mX.size();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
            mV[i] += dt * mA[i];
            mX[i] += dt * mV[i];
        }
    });
    for (std::size_t bi = 0; bi < mBodies.size(); ++bi) mBodies[bi].integrate(bodyForce[bi], bodyTorque[bi], dt);
}

std::int64_t WcsphSolver::advanceTo(double tEnd) {
    std::int64_t k = 0;
    while (mTime < tEnd) {
        step(tEnd);
        ++k;
    }
    return k;
}

}  // namespace aniso::sph
