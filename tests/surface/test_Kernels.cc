// Kernels integrate to 1; Wang's G' gives the same field as Yu & Turk's G.
#include "surface/AnisotropicKernel.h"
#include "core/CubicSpline.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>

using namespace aniso;

namespace {

/// Midpoint-rule integral of a kernel over its bounding box, `n` samples per axis.
double integrate(const KernelMatrix& k, int n) {
    const Vec3d e = k.halfExtent;
    const Vec3d step = 2.0 * e / n;
    double sum = 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int l = 0; l < n; ++l) {
                const Vec3d x = -e + Vec3d((i + 0.5) * step.x(), (j + 0.5) * step.y(), (l + 0.5) * step.z());
                sum += evaluateKernel(k, x);
            }
    return sum * step.prod();
}

NeighbourhoodStats randomStats(std::mt19937& rng, int neighbours) {
    std::uniform_real_distribution<double> u(0.01, 1.0);
    NeighbourhoodStats st;
    double s[3] = {u(rng), u(rng), u(rng)};
    std::sort(s, s + 3, std::greater<double>());
    st.eigenvalues = Eigen::Vector3d(s[0], s[1], s[2]);
    Eigen::Quaterniond q(Eigen::Vector4d::Random().normalized());
    st.eigenvectors = q.toRotationMatrix();
    st.neighboursL = neighbours;
    return st;
}

ResolvedSettings settingsH(double h) {
    ResolvedSettings s;
    s.kernelRadius = h;
    return s;
}

}  // namespace

TEST(Kernels, IsotropicIntegratesToOne) {
    for (double h : {1e-3, 0.1, 4.0, 250.0}) {
        EXPECT_NEAR(integrate(isotropicKernelMatrix(h), 120), 1.0, 2e-3) << "h = " << h;
        EXPECT_DOUBLE_EQ(isotropicKernel(0.0, h), 8.0 / (kPi * h * h * h));
        EXPECT_EQ(isotropicKernel(h, h), 0.0);
    }
}

TEST(Kernels, SplineShapeIsContinuous) {
    EXPECT_DOUBLE_EQ(splineShape(0.0), 1.0);
    EXPECT_NEAR(splineShape(0.5 - 1e-12), splineShape(0.5 + 1e-12), 1e-9);
    EXPECT_DOUBLE_EQ(splineShape(0.5), 0.25);
    EXPECT_DOUBLE_EQ(splineShape(1.0), 0.0);
}

TEST(Kernels, AnisotropicIntegratesToOneAtAnyOrientation) {
    std::mt19937 rng(42);
    for (int trial = 0; trial < 8; ++trial) {
        const NeighbourhoodStats st = randomStats(rng, 100);
        for (double h : {0.05, 3.0}) {
            const ResolvedSettings s = settingsH(h);
            EXPECT_NEAR(integrate(yuTurkKernel(st, s), 110), 1.0, 3e-3) << "trial " << trial;
            EXPECT_NEAR(integrate(wangKernel(st, s), 110), 1.0, 3e-3) << "trial " << trial;
        }
    }
}

TEST(Kernels, WangEqualsYuTurk) {
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int trial = 0; trial < 200; ++trial) {
        const NeighbourhoodStats st = randomStats(rng, 100);
        const ResolvedSettings s = settingsH(0.3);
        const KernelMatrix a = yuTurkKernel(st, s), b = wangKernel(st, s);
        EXPECT_NEAR(std::fabs(b.g.determinant()), a.g.determinant(), 1e-9 * a.g.determinant());
        EXPECT_NEAR(a.det, a.g.determinant(), 1e-9 * a.det);
        EXPECT_DOUBLE_EQ(a.det, b.det);
        for (int k = 0; k < 5; ++k) {
            const Vec3d r(g(rng), g(rng), g(rng));
            EXPECT_NEAR((b.g * r).norm(), (a.g * r).norm(), 1e-12 * (1 + (a.g * r).norm()));
        }
        for (int ax = 0; ax < 3; ++ax) EXPECT_NEAR(a.halfExtent[ax], b.halfExtent[ax], 1e-12);
    }
}

TEST(Kernels, ClampAndFallback) {
    ResolvedSettings s = settingsH(1.0);
    NeighbourhoodStats st;
    st.eigenvalues = Eigen::Vector3d(1.0, 1e-9, 0.0);  // a line: rank 1
    st.neighboursL = 100;
    Eigen::Vector3d t = kernelStretch(st, s);
    EXPECT_NEAR(t[0] / t[1], s.kr, 1e-12);  // clamped to k_r
    EXPECT_NEAR(t[0] / t[2], s.kr, 1e-12);
    EXPECT_NEAR(t.prod(), 1.0, 1e-12);      // volume-preserving
    st.neighboursL = s.nEps - 1;             // few neighbours: k_n I
    t = kernelStretch(st, s);
    EXPECT_EQ(t, Eigen::Vector3d::Constant(s.kn));
    st.neighboursL = 100;
    st.eigenvalues.setZero();                 // coincident particles: s1 == 0
    EXPECT_EQ(kernelStretch(st, s), Eigen::Vector3d::Constant(s.kn));
    // A full isotropic neighbourhood gives T = I: the isotropic kernel.
    st.eigenvalues = Eigen::Vector3d::Constant(0.3);
    EXPECT_TRUE(kernelStretch(st, s).isApprox(Eigen::Vector3d::Ones(), 1e-12));
}
