// Weakly compressible SPH (Becker & Teschner 2007) with Akinci et al. 2012 boundaries and
// two-way coupled rigid boxes. Double precision throughout (positions, velocities, sums).
//
// One step:
//  1. every `resortInterval` steps, fluid particles are re-sorted in Z-order (ids move along);
//  2. neighbour search on a uniform grid (core/NeighbourGrid, cell = h + skin) into compact CSR
//     Verlet lists (fluid-fluid, fluid-boundary, rigid-fluid), rebuilt when a particle has moved
//     more than half the skin, after a re-sort and at every frame start;
//  3. density by summation over fluid and boundary neighbours; Tait pressure, negative clamped;
//  4. accelerations: gravity, symmetric pressure force, artificial viscosity (alpha), boundary
//     pressure (Akinci's p_i / rho_i^2 term) and wall friction (sigma); on rigid particles the opposite forces;
//     Pressure is clamped at 0, so a lone splash particle (density below rho0) would feel no
//     wall; a short-range repulsion from static boundary particles closer than 0.75 d (fluid at rest
//     sits at about 0.85-1 d from them, so hydrostatics are untouched) stops it:
//     a = (psi_b / (rho0 d^3)) 2 c^2 / d (1 - |x_ib| / 0.75 d)^2 x_ib / |x_ib| (not from rigid
//     bodies, whose coupling stays Akinci's alone: it would lift a floating body). A particle between wall particles can pass 0.75 d from all of them, so the
//     container faces add a = 2 c^2 / d (1 - s / 0.5 r)^2 along the inward normal within
//     s < 0.5 r of a face (fluid at rest sits about 0.7 r from it);
//  5. adaptive time step (TimeStep.h), symplectic Euler, rigid-body integration, checks.
#pragma once

#include "core/NeighbourGrid.h"
#include "sph/Kernels.h"
#include "sph/NeighbourLists.h"
#include "sph/RigidBody.h"
#include "sph/SceneConfig.h"

#include <cstdint>
#include <string>
#include <vector>

namespace aniso::sph {

struct SolverOptions {
    int resortInterval = 32;  ///< steps between Z-order re-sorts
    double skin = 0.1;        ///< Verlet skin of the neighbour lists, in units of h (0: rebuild every step)
};

struct StepStats {
    double dt = 0;
    const char* limitedBy = "";
    double maxSpeed = 0;      ///< m/s, after the step
    std::size_t clamped = 0;  ///< particles put back inside the container this step (last resort)
};

class WcsphSolver {
public:
    explicit WcsphSolver(const SceneConfig& scene, SolverOptions options = {});

    const SceneConfig& scene() const { return mScene; }
    std::size_t fluidCount() const { return mX.size(); }
    std::size_t boundaryCount() const { return mBx.size() + mRx.size(); }
    double particleMass() const { return mMass; }
    const CubicKernel& kernel() const { return mKernel; }

    // --- state (arrays in the current particle order; ids identify particles) ---
    double time() const { return mTime; }
    std::int64_t steps() const { return mSteps; }
    std::vector<Vec3d>& positions() { return mX; }
    std::vector<Vec3d>& velocities() { return mV; }
    std::vector<std::int64_t>& ids() { return mId; }
    std::vector<RigidBody>& bodies() { return mBodies; }
    const std::vector<Vec3d>& positions() const { return mX; }
    const std::vector<Vec3d>& velocities() const { return mV; }
    const std::vector<std::int64_t>& ids() const { return mId; }
    const std::vector<RigidBody>& bodies() const { return mBodies; }
    /// Restores time and step counter (resume).
    void setClock(double time, std::int64_t steps) { mTime = time; mSteps = steps; }

    /// Densities and pressures of the current positions (recomputes neighbours). For output.
    void updateDensities();
    const std::vector<double>& densities() const { return mRho; }
    const std::vector<double>& pressures() const { return mP; }

    /// One step that ends at or before `tTarget` (landing exactly on it when it is the limit;
    /// a step just short of the target is split in two halves, so no sliver step is taken).
    /// Throws SimulationError on a blow-up.
    StepStats step(double tTarget);
    /// Steps until time() == tEnd exactly (the last step is shortened). Returns the step count.
    std::int64_t advanceTo(double tEnd);
    const StepStats& lastStats() const { return mStats; }
    /// Forces a rebuild of the neighbour lists at the next step (the driver calls it at every frame
    /// start, so runs resumed from a checkpoint rebuild at the same steps as uninterrupted runs).
    void invalidateNeighbours() { mListsValid = false; }
    std::int64_t neighbourRebuilds() const { return mRebuilds; }

private:
    // The step's parts, one file each: WcsphFluid.cc (fluid terms), WcsphBoundary.cc (Akinci
    // boundary), WcsphRigid.cc (rigid coupling), WcsphChecks.cc (checks); lists: NeighbourLists.h.
    void resort();
    void updateRigidParticles();
    void buildNeighbours();
    void computeDensityPressure();
    void computeAccelerations();
    /// rho + the boundary neighbours' share of fluid particle i's density (at xi), in list order.
    double addBoundaryDensity(std::size_t i, const Vec3d& xi, double rho) const;
    /// a += the boundary forces per unit mass on fluid particle i (at xi, velocity vi, density
    /// rhoi, dpi = p_i / rho_i^2): Akinci's pressure term, wall friction, the repulsions.
    void addBoundaryAcceleration(std::size_t i, const Vec3d& xi, const Vec3d& vi, double rhoi, double dpi,
                                 Vec3d& a) const;
    void computeRigidForces(std::vector<Vec3d>& force, std::vector<Vec3d>& torque);
    void checkAndClamp();
    struct PlannedStep {
        double dt;              ///< s
        bool lands;             ///< dt ends the step exactly at the target time
        const char* limitedBy;  ///< TimeStep.h's limit
        double maxSpeed;        ///< m/s, fluid and rigid particles, before the step
    };
    /// The step's length towards tTarget (TimeStep.h; halved just short of the target). Throws
    /// SimulationError on non-finite velocities or a collapsed step.
    PlannedStep planStep(double tTarget) const;
    /// Symplectic Euler for the fluid, then the rigid bodies (their forces and torques).
    void integrate(double dt, const std::vector<Vec3d>& bodyForce, const std::vector<Vec3d>& bodyTorque);
    double repulsionStrength() const;
    static constexpr double kRepulsionRange = 0.75;  ///< in rest spacings d
    static constexpr double kRepulsionGain = 2.0;
    double maxDisplacementSinceBuild() const;

    SceneConfig mScene;
    SolverOptions mOptions;
    CubicKernel mKernel;
    double mR = 0, mD = 0, mH = 0, mMass = 0, mB = 0;

    // fluid
    std::vector<Vec3d> mX, mV, mA;
    std::vector<std::int64_t> mId;
    std::vector<double> mRho, mP, mDp;  ///< density, pressure, p / rho^2
    // static boundary
    std::vector<Vec3d> mBx;
    std::vector<double> mBpsi;
    // rigid boundary particles (world), body index and psi
    std::vector<RigidBody> mBodies;
    std::vector<Vec3d> mRx, mRv;
    std::vector<double> mRpsi;
    std::vector<std::uint32_t> mRbody;
    std::vector<std::uint32_t> mBodyStart;  ///< first rigid particle of each body (+ end)

    NeighbourGrid mFluidGrid, mStaticGrid, mRigidGrid, mContactGrid;
    double mSkin = 0;
    bool mListsValid = false;
    std::int64_t mRebuilds = 0;
    std::vector<Vec3d> mXBuild, mRxBuild;          ///< positions when the lists were built
    NeighbourLists mLists;  ///< boundary indices >= mBx.size() are rigid particles

    double mTime = 0;
    std::int64_t mSteps = 0;
    bool mNeighboursFresh = false;
    StepStats mStats;
    double mContactK = 0;  ///< penalty stiffness per unit particle mass, 1/s^2
};

}  // namespace aniso::sph
