#include "sph/WcsphSolver.h"

#include <algorithm>
#include <cmath>

// The boundary's terms (Akinci et al. 2012; steps 3-4 of WcsphSolver.h): static and rigid
// boundary particles of volume psi / rho0 in the density sum and the pressure force, wall
// friction, and the short-range repulsion from static particles and container faces.

namespace aniso::sph {

double WcsphSolver::repulsionStrength() const {
    // Per unit psi: K = kRepulsionGain c^2 / d / (rho0 d^3); a lone particle arriving at up to
    // about 0.19 c stops before the wall face.
    return kRepulsionGain * mScene.speedOfSound * mScene.speedOfSound / mD / (mScene.restDensity * mD * mD * mD);
}

double WcsphSolver::addBoundaryDensity(std::size_t i, const Vec3d& xi, double rho) const {
    const double h2 = mH * mH;
    const std::uint32_t nStatic = std::uint32_t(mBx.size());
    for (std::uint32_t s = mLists.boundaryOffset[i], e = mLists.boundaryOffset[i + 1]; s < e; ++s) {
        const std::uint32_t b = mLists.boundary[s];
        const bool st = b < nStatic;
        const double r2 = (xi - (st ? mBx[b] : mRx[b - nStatic])).squaredNorm();
        if (r2 < h2) rho += (st ? mBpsi[b] : mRpsi[b - nStatic]) * mKernel.W(std::sqrt(r2));
    }
    return rho;
}

void WcsphSolver::addBoundaryAcceleration(std::size_t i, const Vec3d& xi, const Vec3d& vi, double rhoi, double dpi,
                                          Vec3d& a) const {
    const double c = mScene.speedOfSound, h = mH;
    const double sigma = mScene.wallFriction;
    const double eps = 0.01 * h * h, h2 = h * h;
    const double repR0 = kRepulsionRange * mD, repK = repulsionStrength();
    const Box& box = mScene.container;
    const double wallR0 = 0.5 * mR, wallK = 2 * c * c / mD;
    const std::uint32_t nStatic = std::uint32_t(mBx.size());
    const double dpb = dpi;  // Akinci et al. 2012, eq. 10: -m_i psi_b p_i / rho_i^2 gradW
    const double nub = sigma * h * c / (2 * rhoi);
    for (std::uint32_t s = mLists.boundaryOffset[i], e = mLists.boundaryOffset[i + 1]; s < e; ++s) {
        const std::uint32_t b = mLists.boundary[s];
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
}

}  // namespace aniso::sph
