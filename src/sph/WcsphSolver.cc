#include "sph/WcsphSolver.h"

#include "core/Errors.h"
#include "sph/BoundaryParticles.h"
#include "sph/SphErrors.h"
#include "sph/TimeStep.h"
#include "sph/ZOrder.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace aniso::sph {

namespace {

constexpr std::size_t kChunk = 256;

bool insideAny(const Vec3d& x, const std::vector<Box>& boxes, double margin) {
    for (const Box& b : boxes)
        if ((x.array() > b.min.array() - margin).all() && (x.array() < b.max.array() + margin).all()) return true;
    return false;
}

std::string vecStr(const Vec3d& v) {
    std::ostringstream o;
    o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
    return o.str();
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

double WcsphSolver::repulsionStrength() const {
    // Per unit psi: K = kRepulsionGain c^2 / d / (rho0 d^3); a lone particle arriving at up to
    // about 0.19 c stops before the wall face.
    return kRepulsionGain * mScene.speedOfSound * mScene.speedOfSound / mD / (mScene.restDensity * mD * mD * mD);
}

void WcsphSolver::resort() {
    const auto perm = zOrderPermutation(mX, mH);
    applyPermutation(mX, perm);
    applyPermutation(mV, perm);
    applyPermutation(mId, perm);
}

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

bool WcsphSolver::needsStaticQuery(const Vec3d& x) const {
    const double reach = mH + mSkin;
    const Box& c = mScene.container;
    if ((x.array() < c.min.array() + reach).any() || (x.array() > c.max.array() - reach).any()) return true;
    for (const Box& b : mScene.obstacles)
        if ((x.array() > b.min.array() - reach).all() && (x.array() < b.max.array() + reach).all()) return true;
    return false;
}

void WcsphSolver::buildNeighbours() {
    const std::size_t n = mX.size();
    const double reach = mH + mSkin;
    try {
        mFluidGrid = NeighbourGrid(mX, reach);
    } catch (const std::invalid_argument& e) {
        throw SimulationError(std::string("simulation blew up at t = ") + std::to_string(mTime) + " s: " + e.what());
    }
    if (!mRx.empty()) mRigidGrid = NeighbourGrid(mRx, reach);
    const std::size_t nChunks = (n + kChunk - 1) / kChunk;
    mChunkF.resize(nChunks);
    mChunkB.resize(nChunks);
    mFOff.assign(n + 1, 0);
    mBOff.assign(n + 1, 0);
    const std::uint32_t nStatic = std::uint32_t(mBx.size());
    const bool rigid = !mRx.empty();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nChunks, 1), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t c = rg.begin(); c < rg.end(); ++c) {
            auto& fb = mChunkF[c];
            auto& bb = mChunkB[c];
            fb.clear();
            bb.clear();
            for (std::size_t i = c * kChunk, e = std::min(n, (c + 1) * kChunk); i < e; ++i) {
                const std::size_t f0 = fb.size(), b0 = bb.size();
                const Vec3d xi = mX[i];
                mFluidGrid.forEachWithin(xi, reach, [&](std::uint32_t j, const Vec3d&) {
                    if (j != i) fb.push_back(j);
                });
                if (needsStaticQuery(xi))
                    mStaticGrid.forEachWithin(xi, reach, [&](std::uint32_t j, const Vec3d&) { bb.push_back(j); });
                if (rigid)
                    mRigidGrid.forEachWithin(xi, reach, [&](std::uint32_t j, const Vec3d&) { bb.push_back(nStatic + j); });
                mFOff[i + 1] = std::uint32_t(fb.size() - f0);
                mBOff[i + 1] = std::uint32_t(bb.size() - b0);
            }
        }
    });
    for (std::size_t i = 0; i < n; ++i) {
        mFOff[i + 1] += mFOff[i];
        mBOff[i + 1] += mBOff[i];
    }
    mFNb.resize(mFOff[n]);
    mBNb.resize(mBOff[n]);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nChunks, 1), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t c = rg.begin(); c < rg.end(); ++c) {
            std::copy(mChunkF[c].begin(), mChunkF[c].end(), mFNb.begin() + mFOff[c * kChunk]);
            std::copy(mChunkB[c].begin(), mChunkB[c].end(), mBNb.begin() + mBOff[c * kChunk]);
        }
    });
    // Transposed lists rigid particle -> fluid particles (in fluid order: deterministic).
    if (rigid) {
        const std::size_t nr = mRx.size();
        mROff.assign(nr + 1, 0);
        for (std::uint32_t b : mBNb)
            if (b >= nStatic) ++mROff[b - nStatic + 1];
        for (std::size_t k = 0; k < nr; ++k) mROff[k + 1] += mROff[k];
        mRNb.resize(mROff[nr]);
        std::vector<std::uint32_t> fill(mROff.begin(), mROff.end() - 1);
        for (std::size_t i = 0; i < n; ++i)
            for (std::uint32_t s = mBOff[i]; s < mBOff[i + 1]; ++s)
                if (mBNb[s] >= nStatic) mRNb[fill[mBNb[s] - nStatic]++] = std::uint32_t(i);
    }
    mXBuild = mX;
    mRxBuild = mRx;
    mListsValid = true;
}

double WcsphSolver::maxDisplacementSinceBuild() const {
    const std::size_t n = mX.size();
    double d2 = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 4096), 0.0,
        [&](const tbb::blocked_range<std::size_t>& rg, double m) {
            for (std::size_t i = rg.begin(); i < rg.end(); ++i) m = std::max(m, (mX[i] - mXBuild[i]).squaredNorm());
            return m;
        },
        [](double a, double b) { return std::max(a, b); });
    for (std::size_t k = 0; k < mRx.size(); ++k) d2 = std::max(d2, (mRx[k] - mRxBuild[k]).squaredNorm());
    return std::sqrt(d2);
}

void WcsphSolver::computeDensityPressure() {
    const std::size_t n = mX.size();
    mRho.resize(n);
    mP.resize(n);
    const double rho0 = mScene.restDensity, gamma = mScene.gamma;
    const double h2 = mH * mH;
    mDp.resize(n);
    const std::uint32_t nStatic = std::uint32_t(mBx.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 512), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
            const Vec3d xi = mX[i];
            double fluid = mKernel.W0();
            for (std::uint32_t s = mFOff[i], e = mFOff[i + 1]; s < e; ++s) {
                const double r2 = (xi - mX[mFNb[s]]).squaredNorm();
                if (r2 < h2) fluid += mKernel.W(std::sqrt(r2));
            }
            double rho = mMass * fluid;
            for (std::uint32_t s = mBOff[i], e = mBOff[i + 1]; s < e; ++s) {
                const std::uint32_t b = mBNb[s];
                const bool st = b < nStatic;
                const double r2 = (xi - (st ? mBx[b] : mRx[b - nStatic])).squaredNorm();
                if (r2 < h2) rho += (st ? mBpsi[b] : mRpsi[b - nStatic]) * mKernel.W(std::sqrt(r2));
            }
            mRho[i] = rho;
            const double q = rho / rho0;
            double qg;
            if (gamma == 7) {
                const double q2 = q * q;
                qg = q2 * q2 * q2 * q;
            } else qg = std::pow(q, gamma);
            mP[i] = std::max(0.0, mB * (qg - 1));
            mDp[i] = mP[i] / (rho * rho);
        }
    });
}

void WcsphSolver::updateDensities() {
    updateRigidParticles();
    buildNeighbours();
    computeDensityPressure();
    mListsValid = false;  // the next step rebuilds, whether or not a frame was written
}

void WcsphSolver::computeAccelerations() {
    const std::size_t n = mX.size();
    mA.resize(n);
    const double c = mScene.speedOfSound, h = mH, m = mMass;
    const double alpha = mScene.viscosity, sigma = mScene.wallFriction;
    const double eps = 0.01 * h * h, h2 = h * h;
    const double repR0 = kRepulsionRange * mD, repK = repulsionStrength();
    const Box& box = mScene.container;
    const double wallR0 = 0.5 * mR, wallK = 2 * c * c / mD;
    const Vec3d g = mScene.gravity;
    const std::uint32_t nStatic = std::uint32_t(mBx.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 512), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
            const Vec3d xi = mX[i], vi = mV[i];
            const double rhoi = mRho[i];
            const double dpi = mDp[i];
            Vec3d a = g;
            for (std::uint32_t s = mFOff[i], e = mFOff[i + 1]; s < e; ++s) {
                const std::uint32_t j = mFNb[s];
                const Vec3d r = xi - mX[j];
                const double r2 = r.squaredNorm();
                if (r2 >= h2) continue;
                const Vec3d gw = mKernel.gradW(r, std::sqrt(r2));
                const double rhoj = mRho[j];
                double coef = dpi + mDp[j];
                const double vr = (vi - mV[j]).dot(r);
                if (vr < 0 && alpha > 0) {
                    const double nu = 2 * alpha * h * c / (rhoi + rhoj);
                    coef += -nu * vr / (r2 + eps);
                }
                a -= (m * coef) * gw;
            }
            const double dpb = dpi;  // Akinci et al. 2012, eq. 10: -m_i psi_b p_i / rho_i^2 gradW
            const double nub = sigma * h * c / (2 * rhoi);
            for (std::uint32_t s = mBOff[i], e = mBOff[i + 1]; s < e; ++s) {
                const std::uint32_t b = mBNb[s];
                Vec3d r, vb;
                double psi;
                if (b < nStatic) {
                    r = xi - mBx[b];
                    vb = Vec3d::Zero();
                    psi = mBpsi[b];
                } else {
                    r = xi - mRx[b - nStatic];
                    vb = mRv[b - nStatic];
                    psi = mRpsi[b - nStatic];
                }
                const double r2 = r.squaredNorm();
                if (r2 >= h2) continue;
                const Vec3d gw = mKernel.gradW(r, std::sqrt(r2));
                double coef = dpb;
                if (sigma > 0) {
                    const double vr = (vi - vb).dot(r);
                    if (vr < 0) coef += -nub * vr / (r2 + eps);
                }
                a -= (psi * coef) * gw;
                if (r2 < repR0 * repR0 && b < nStatic) {  // short-range wall repulsion (see header)
                    const double len = std::sqrt(r2);
                    const double t = 1 - len / repR0;
                    a += (psi * repK * t * t / len) * r;
                }
            }
            // Container faces: the same safety for particles that slip between wall particles.
            for (int ax = 0; ax < 3; ++ax) {
                const double lo = xi[ax] - box.min[ax], hi = box.max[ax] - xi[ax];
                if (lo < wallR0) { const double t = 1 - std::max(lo, 0.0) / wallR0; a[ax] += wallK * t * t; }
                if (hi < wallR0) { const double t = 1 - std::max(hi, 0.0) / wallR0; a[ax] -= wallK * t * t; }
            }
            mA[i] = a;
        }
    });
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
            for (std::uint32_t s = mROff[k]; s < mROff[k + 1]; ++s) {
                const std::uint32_t i = mRNb[s];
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

StepStats WcsphSolver::step(double tTarget) {
    if (mOptions.resortInterval > 0 && mSteps % mOptions.resortInterval == 0) {
        resort();
        mListsValid = false;
    }
    updateRigidParticles();
    // Verlet lists: reuse while no particle moved more than half the skin since they were built.
    if (!mListsValid || 2 * maxDisplacementSinceBuild() > mSkin) {
        buildNeighbours();
        ++mRebuilds;
    }
    computeDensityPressure();
    computeAccelerations();
    std::vector<Vec3d> bodyForce, bodyTorque;
    if (!mBodies.empty()) {
        if (mBodies.size() > 1) mContactGrid = NeighbourGrid(mRx, 2 * mR);
        computeRigidForces(bodyForce, bodyTorque);
    }

    // Time step from the current velocities and accelerations.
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

    // Symplectic Euler.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
            mV[i] += dt * mA[i];
            mX[i] += dt * mV[i];
        }
    });
    for (std::size_t bi = 0; bi < mBodies.size(); ++bi) mBodies[bi].integrate(bodyForce[bi], bodyTorque[bi], dt);

    mStats = StepStats{};
    mStats.dt = dt;
    mStats.limitedBy = lands ? "frame" : ts.limitedBy;
    mStats.maxSpeed = vmax;
    checkAndClamp();
    mTime = lands ? tTarget : mTime + dt;
    ++mSteps;
    return mStats;
}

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

std::int64_t WcsphSolver::advanceTo(double tEnd) {
    std::int64_t k = 0;
    while (mTime < tEnd) {
        step(tEnd);
        ++k;
    }
    return k;
}

}  // namespace aniso::sph
