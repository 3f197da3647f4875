// The cubic spline kernel of docs/method.md (notation), support radius h (W = 0 for |r| >= h):
// W(r, h) = 8 / (pi h^3) P(|r| / h), with P and dP/dq from core/CubicSpline.h.
// The simulator uses h = 4 r (two rest spacings), as SPlisHSPlasH does.
#pragma once

#include "core/CubicSpline.h"
#include "core/ParticleFrame.h"

#include <cmath>

namespace aniso::sph {

class CubicKernel {
public:
    CubicKernel() = default;
    explicit CubicKernel(double h) : mH(h), mInvH(1 / h), mK(isotropicKernelFactor(h)) {}

    double support() const { return mH; }
    double W0() const { return mK; }

    double W(double r) const { return mK * splineShape(r * mInvH); }
    /// Gradient with respect to x_i of W(x_i - x_j): `r` = x_i - x_j, `len` = |r| > 0.
    Vec3d gradW(const Vec3d& r, double len) const {
        if (len <= 1e-12 * mH) return Vec3d::Zero();
        // dW/dr = mK dP/dq / h; direction r / len.
        return r * (mK * splineShapeDerivative(len * mInvH) * mInvH / len);
    }

private:
    double mH = 1, mInvH = 1, mK = 0;
};

}  // namespace aniso::sph
