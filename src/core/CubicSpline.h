// The cubic spline kernel (docs/method.md, notation), the one definition every part uses: the
// surface methods (isotropic, Yu & Turk, Wang; the velocity field) and the simulator (sph/Kernels.h).
// The SIMD copies evaluate the same arithmetic on packs (surface/SumsKernel.h: splineShape4, bit
// for bit; vdb/SplatRows.cc: P from q^2 in float rows) and are tested against it.
#pragma once

#include <cmath>

namespace aniso {

constexpr double kPi = 3.14159265358979323846;

/// P(q), the cubic spline with support 1: 1 - 6q^2 + 6q^3 for q < 1/2, 2(1-q)^3 for q < 1, else 0.
template <class T>
inline T splineShape(T q) {
    if (q < T(0.5)) return T(1) - T(6) * q * q * (T(1) - q);
    if (q < T(1)) {
        const T a = T(1) - q;
        return T(2) * a * a * a;
    }
    return T(0);
}

/// dP/dq: 6q (3q - 2) for q < 1/2, -6 (1 - q)^2 for q < 1, else 0 (continuous: -3/2 at q = 1/2).
template <class T>
inline T splineShapeDerivative(T q) {
    if (q < T(0.5)) return T(6) * q * (T(3) * q - T(2));
    if (q < T(1)) {
        const T a = T(1) - q;
        return T(-6) * a * a;
    }
    return T(0);
}

/// 8 / (pi h^3): the factor that makes W integrate to 1 over space. Units: 1 / length^3.
inline double isotropicKernelFactor(double h) { return 8.0 / (kPi * h * h * h); }

/// W_iso(r, h) = 8 / (pi h^3) P(|r| / h); integrates to 1 over space. Units: 1 / length^3.
inline double isotropicKernel(double distance, double h) {
    return isotropicKernelFactor(h) * splineShape(distance / h);
}

}  // namespace aniso
