#include "sph/WcsphSolver.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

// Two-way rigid coupling (step 4-5 of WcsphSolver.h): the bodies' boundary particles follow the
// bodies; the fluid's forces on them (the opposite of Akinci's boundary terms) and penalty
// contacts with the walls and other bodies sum to each body's force and torque.

namespace aniso::sph {

void WcsphSolver::updateRigidParticles() {
    for (std::size_t bi = 0; bi < mBodies.size(); ++bi) {
        const RigidBody& b = mBodies[bi];
        const Eigen::Matrix3d R = b.rotation();
        for (std::uint32_t k = mBodyStart[bi], e = mBodyStart[bi + 1]; k < e; ++k) {
            mRx[k] = b.position + R * b.localParticles[k - mBodyStart[bi]];
            mRv[k] = b.pointVelocity(mRx[k]);
        }
    }
}

void WcsphSolver::computeRigidForces(std::vector<Vec3d>& force, std::vector<Vec3d>& torque) {
    const std::size_t nr = mRx.size();
    std::vector<Vec3d> f(nr, Vec3d::Zero());
    const double c = mScene.speedOfSound, h = mH, m = mMass;
    const double sigma = mScene.wallFriction, eps = 0.01 * h * h;
    const double contact = 2 * mR;
    const double zeta = 0.5, mu = 0.3;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nr, 256), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t k = rg.begin(); k < rg.end(); ++k) {
            const Vec3d xk = mRx[k], vk = mRv[k];
            const double psi = mRpsi[k];
            Vec3d fk = Vec3d::Zero();
            // Fluid on the particle: the opposite of the boundary terms of computeAccelerations.
            for (std::uint32_t s = mLists.rigidOffset[k]; s < mLists.rigidOffset[k + 1]; ++s) {
                const std::uint32_t i = mLists.rigidFluid[s];
                const Vec3d r = mX[i] - xk;
                const double len = r.norm();
                if (len >= h) continue;
                const Vec3d gw = mKernel.gradW(r, len);
                const double rhoi = mRho[i];
                double coef = mP[i] / (rhoi * rhoi);
                if (sigma > 0) {
                    const double vr = (mV[i] - vk).dot(r);
                    if (vr < 0) coef += -(sigma * h * c / (2 * rhoi)) * vr / (len * len + eps);
                }
                fk += (m * psi * coef) * gw;
            }
            // Penalty contacts with static boundary particles and other bodies' particles.
            const RigidBody& body = mBodies[mRbody[k]];
            const std::size_t nk = mBodyStart[mRbody[k] + 1] - mBodyStart[mRbody[k]];
            const double mk = body.mass / std::max<double>(1.0, double(nk) / 12.0);  // mass per face contact
            auto spring = [&](const Vec3d& xo, const Vec3d& vo, double mo) {
                const Vec3d r = xk - xo;
                const double len = r.norm();
                if (len >= contact || len <= 1e-12) return;
                const Vec3d nrm = r / len;
                const double meff = std::min(mk, mo);
                const double kp = mContactK * meff;
                const double cp = 2 * zeta * std::sqrt(kp * meff);
                const Vec3d vrel = vk - vo;
                const double vn = vrel.dot(nrm);
                const Vec3d vt = vrel - vn * nrm;
                fk += (kp * (contact - len) - cp * vn) * nrm - (mu * cp) * vt;
            };
            mStaticGrid.forEachWithin(xk, contact, [&](std::uint32_t, const Vec3d& xo) { spring(xo, Vec3d::Zero(), mk); });
            if (mBodies.size() > 1)
                mContactGrid.forEachWithin(xk, contact, [&](std::uint32_t o, const Vec3d& xo) {
                    if (mRbody[o] == mRbody[k]) return;
                    const RigidBody& ob = mBodies[mRbody[o]];
                    const std::size_t no = mBodyStart[mRbody[o] + 1] - mBodyStart[mRbody[o]];
                    spring(xo, mRv[o], ob.mass / std::max<double>(1.0, double(no) / 12.0));
                });
            f[k] = fk;
        }
    });
    force.assign(mBodies.size(), Vec3d::Zero());
    torque.assign(mBodies.size(), Vec3d::Zero());
    for (std::size_t bi = 0; bi < mBodies.size(); ++bi) {
        force[bi] = mBodies[bi].mass * mScene.gravity;
        for (std::uint32_t k = mBodyStart[bi]; k < mBodyStart[bi + 1]; ++k) {
            force[bi] += f[k];
            torque[bi] += (mRx[k] - mBodies[bi].position).cross(f[k]);
        }
    }
}

}  // namespace aniso::sph
