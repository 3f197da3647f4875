#include "surface/AnisotropicKernel.h"

#include "surface/CubicSpline.h"

#include <algorithm>
#include <cmath>

namespace aniso {

Eigen::Vector3d kernelStretch(const NeighbourhoodStats& st, const ResolvedSettings& s) {
    const Eigen::Vector3d& sv = st.eigenvalues;
    if (st.neighboursL < s.nEps || !(sv[0] > 0)) return Eigen::Vector3d::Constant(s.kn);
    const double floor = sv[0] / s.kr;
    Eigen::Vector3d t(sv[0], std::max(sv[1], floor), std::max(sv[2], floor));
    if (s.scale == KernelScale::YuTurkKs) return s.ks * t;
    return t / std::cbrt(t[0] * t[1] * t[2]);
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
