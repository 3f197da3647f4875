#include "surface/AnisotropicKernel.h"

#include "core/CubicSpline.h"

#include <algorithm>
#include <cmath>

namespace aniso {

Eigen::Vector3d kernelStretch(const NeighbourhoodStats& st, const ResolvedSettings& s) {
    const Eigen::Vector3d& sv = st.eigenvalues;
    if (st.neighboursL < s.nEps || !(sv[0] > 0) || !std::isfinite(sv[0])) return Eigen::Vector3d::Constant(s.kn);
    // In ratios to s1 (each in [1/k_r, 1]): t1 t2 t3 cannot underflow to 0 for a clump whose
    // spread is far below the spacing (s1 ~ 1e-200 gave 0 and an infinite T), nor overflow.
    const double floor = 1.0 / s.kr;
    const Eigen::Vector3d u(1.0, std::max(sv[1] / sv[0], floor), std::max(sv[2] / sv[0], floor));
    if (s.scale == KernelScale::YuTurkKs) return (s.ks * sv[0]) * u;
    return u / std::cbrt(u[0] * u[1] * u[2]);
}

namespace {
KernelMatrix finish(const Eigen::Matrix3d& g, const Eigen::Matrix3d& r, const Eigen::Vector3d& t, double h) {
    KernelMatrix k;
    k.g = g;
    k.det = 1.0 / (h * h * h * t[0] * t[1] * t[2]);
    for (int a = 0; a < 3; ++a) {
        double e2 = 0;
        for (int c = 0; c < 3; ++c) e2 += (r(a, c) * h * t[c]) * (r(a, c) * h * t[c]);
        k.halfExtent[a] = std::sqrt(e2);
    }
    return k;
}
}  // namespace

KernelMatrix yuTurkKernel(const NeighbourhoodStats& st, const ResolvedSettings& s) {
    const Eigen::Vector3d t = kernelStretch(st, s);
    const Eigen::Matrix3d& r = st.eigenvectors;
    const Eigen::Matrix3d g = (1.0 / s.kernelRadius) * r * t.cwiseInverse().asDiagonal() * r.transpose();
    return finish(g, r, t, s.kernelRadius);
}

KernelMatrix wangKernel(const NeighbourhoodStats& st, const ResolvedSettings& s) {
    const Eigen::Vector3d t = kernelStretch(st, s);
    const Eigen::Matrix3d& r = st.eigenvectors;
    const Eigen::Matrix3d g = (1.0 / s.kernelRadius) * t.cwiseInverse().asDiagonal() * r.transpose();
    return finish(g, r, t, s.kernelRadius);
}

KernelMatrix isotropicKernelMatrix(double h) {
    KernelMatrix k;
    k.g = Eigen::Matrix3d::Identity() / h;
    k.det = 1.0 / (h * h * h);
    k.halfExtent = Vec3d::Constant(h);
    return k;
}

double evaluateKernel(const KernelMatrix& k, const Vec3d& offset) {
    return 8.0 / kPi * k.det * splineShape((k.g * offset).norm());
}

}  // namespace aniso
