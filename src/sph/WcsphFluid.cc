#include "sph/WcsphSolver.h"

#include "sph/ZOrder.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>

// The fluid's own terms (steps 1, 3, 4 of WcsphSolver.h): the Z-order re-sort, the density
// summation over fluid neighbours with Tait's pressure, and the pressure and viscosity forces
// between fluid particles; the boundary's share of each sum is added in WcsphBoundary.cc.

namespace aniso::sph {

void WcsphSolver::resort() {
    const auto perm = zOrderPermutation(mX, mH);
    applyPermutation(mX, perm);
    applyPermutation(mV, perm);
    applyPermutation(mId, perm);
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
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 512), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
            const Vec3d xi = mX[i];
            double fluid = mKernel.W0();
            for (std::uint32_t s = mLists.fluidOffset[i], e = mLists.fluidOffset[i + 1]; s < e; ++s) {
                const double r2 = (xi - mX[mLists.fluid[s]]).squaredNorm();
                if (r2 < h2) fluid += mKernel.W(std::sqrt(r2));
            }
            const double rho = addBoundaryDensity(i, xi, mMass * fluid);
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

void WcsphSolver::computeAccelerations() {
    const std::size_t n = mX.size();
    mA.resize(n);
    const double c = mScene.speedOfSound, h = mH, m = mMass;
    const double alpha = mScene.viscosity;
    const double eps = 0.01 * h * h, h2 = h * h;
    const Vec3d g = mScene.gravity;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 512), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
            const Vec3d xi = mX[i], vi = mV[i];
            const double rhoi = mRho[i];
            const double dpi = mDp[i];
            Vec3d a = g;
            for (std::uint32_t s = mLists.fluidOffset[i], e = mLists.fluidOffset[i + 1]; s < e; ++s) {
                const std::uint32_t j = mLists.fluid[s];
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
            addBoundaryAcceleration(i, xi, vi, rhoi, dpi, a);
            mA[i] = a;
        }
    });
}

}  // namespace aniso::sph
