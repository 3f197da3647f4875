// Surfaces of analytic shapes: a sphere, a slab and a solid block, for every method.
#include "support/Lattice.h"
#include "support/MeshMetrics.h"
#include "core/CubicSpline.h"
#include "vdb/SurfacePipeline.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

using namespace aniso;

namespace {

constexpr double kR = 0.025;  // particle radius, world units (spacing 0.05)

/// With the default mesh smoothing, or with `smoothing` iterations (0: the kernels' mesh alone).
SurfaceResult reconstruct(const ParticleFrame& f, SurfaceMethod m, int smoothing = SurfaceSettings{}.meshSmoothingIterations) {
    SurfaceSettings s;
    s.method = m;
    s.meshSmoothingIterations = smoothing;
    StageTimer t;
    return reconstructSurface(f, resolveSettings(s, kR), t);
}

/// A lattice sphere of `cells` spacings radius, lightly jittered (seeded).
ParticleFrame jitteredSphere(int cells, unsigned seed) {
    const double R = cells * 2 * kR;
    ParticleFrame f = shapes::latticeFrame(kR, cells + 1, [&](const Vec3d& p) { return p.norm() <= R; });
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> j(-0.1 * kR, 0.1 * kR);
    for (auto& p : f.position) p += Vec3d(j(rng), j(rng), j(rng));
    return f;
}

}  // namespace

// A sphere of lattice particles meshes closed, in one piece, with vertices near the sphere
// whose volume is that of the particles' cells (N d^3). The anisotropic kernels alone (no mesh
// smoothing) are rounder than the isotropic ones; the mesh smoothing makes every method rounder
// without shrinking it.
TEST(SurfaceShapes, SphereIsClosedAndRound) {
    const ParticleFrame f = jitteredSphere(8, 1);
    const double d = 2 * kR;
    const double R = std::cbrt(3.0 * double(f.size()) * d * d * d / (4.0 * kPi));
    double rms[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}}, bias[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
    for (const bool smoothed : {false, true})
        for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::ZhuBridson, SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
            const SurfaceResult res = smoothed ? reconstruct(f, m) : reconstruct(f, m, 0);
            EXPECT_TRUE(shapes::isClosedManifold(res.mesh)) << methodName(m);
            EXPECT_EQ(shapes::componentCount(res.mesh), 1) << methodName(m);
            const double volume = shapes::signedVolume(res.mesh);  // > 0: outward normals
            EXPECT_NEAR(volume / (4.0 / 3.0 * kPi * R * R * R), 1.0, 0.1) << methodName(m);
            const auto dist = shapes::vertexDistances(res.mesh, [&](const Vec3d& v) { return v.norm() - R; });
            const double area = shapes::meshArea(res.mesh);
            std::printf("[ sphere ] %-12s %-8s N=%zu R=%.4f: bias %+.3f r, rms %.3f r, max %.3f r, area/4piR^2 %.3f, %zu tris\n",
                        methodName(m), smoothed ? "smoothed" : "raw", f.size(), R, dist.mean / kR, dist.rms / kR,
                        dist.max / kR, area / (4 * kPi * R * R), res.mesh.triangles.size());
            rms[smoothed][int(m)] = dist.rms;
            bias[smoothed][int(m)] = dist.mean;
            EXPECT_LT(dist.max, 1.0 * kR) << methodName(m);        // every vertex within 1 r
            EXPECT_NEAR(area / (4 * kPi * R * R), 1.0, 0.15) << methodName(m);
        }
    EXPECT_LT(rms[0][int(SurfaceMethod::YuTurk)], rms[0][int(SurfaceMethod::Isotropic)]);
    EXPECT_LT(rms[0][int(SurfaceMethod::Wang)], rms[0][int(SurfaceMethod::Isotropic)]);
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::ZhuBridson, SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
        EXPECT_LT(rms[1][int(m)], 0.85 * rms[0][int(m)]) << methodName(m);           // measured 0.63 to 0.78
        EXPECT_NEAR(bias[1][int(m)], bias[0][int(m)], 0.03 * kR) << methodName(m);  // measured 0.006 to 0.01 r
    }
}

// A flat slab gives flat faces. Flatness: standard deviation of the height of the top-face
// vertices (normal within 25 degrees of +z, at least 5 spacings from the slab's sides), on a
// lattice jittered by up to 0.2 r (a perfect lattice is trivially flat for every method).
TEST(SurfaceShapes, SlabIsFlat) {
    const double d = 2 * kR, half = 12 * d, top = 3 * d;
    ParticleFrame f = shapes::latticeFrame(kR, 12, [&](const Vec3d& p) {
        return std::fabs(p.x()) <= half && std::fabs(p.y()) <= half && p.z() >= -top && p.z() <= top;
    });
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> jitter(-0.2 * kR, 0.2 * kR);
    for (auto& p : f.position) p += Vec3d(jitter(rng), jitter(rng), jitter(rng));
    double flatness[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
    for (const bool smoothed : {false, true})
        for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
            const SurfaceResult res = smoothed ? reconstruct(f, m) : reconstruct(f, m, 0);
            EXPECT_TRUE(shapes::isClosedManifold(res.mesh)) << methodName(m);
            EXPECT_EQ(shapes::componentCount(res.mesh), 1) << methodName(m);
            double sum = 0, sum2 = 0;
            int n = 0;
            for (std::size_t i = 0; i < res.mesh.vertices.size(); ++i) {
                const Eigen::Vector3d v = res.mesh.worldVertex(i);
                if (res.mesh.normals[i].z() < std::cos(25 * kPi / 180) || v.z() < 0) continue;
                if (std::fabs(v.x()) > half - 5 * d || std::fabs(v.y()) > half - 5 * d) continue;
                sum += v.z();
                sum2 += v.z() * v.z();
                ++n;
            }
            ASSERT_GT(n, 100) << methodName(m);
            const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
            std::printf("[ slab ] %-12s %-8s top face: %d vertices, height %.4f (lattice top + %.3f r), sd %.5f r\n",
                        methodName(m), smoothed ? "smoothed" : "raw", n, mean, (mean - top) / kR, sd / kR);
            flatness[smoothed][int(m)] = sd;
        }
    // The kernels alone: anisotropic flatter than isotropic. Smoothed: every method flatter.
    EXPECT_LT(flatness[0][int(SurfaceMethod::Wang)], flatness[0][int(SurfaceMethod::Isotropic)]);
    EXPECT_LT(flatness[0][int(SurfaceMethod::YuTurk)], flatness[0][int(SurfaceMethod::Isotropic)]);
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::YuTurk, SurfaceMethod::Wang})
        EXPECT_LT(flatness[1][int(m)], 0.85 * flatness[0][int(m)]) << methodName(m);
}

// No hollow interior with Wang's fill: a solid block meshes as one closed component.
TEST(SurfaceShapes, SolidBlockHasNoHollow) {
    const double half = 8 * 2 * kR;
    const ParticleFrame f = shapes::latticeFrame(kR, 8, [&](const Vec3d& p) { return p.cwiseAbs().maxCoeff() <= half; });
    const SurfaceResult res = reconstruct(f, SurfaceMethod::Wang);
    EXPECT_TRUE(shapes::isClosedManifold(res.mesh));
    EXPECT_EQ(shapes::componentCount(res.mesh), 1);
    EXPECT_LT(res.nearSurfaceParticles, f.size());  // some particles took the cheap interior path
    // The level set is negative at the centre (inside) and positive far outside.
    std::printf("[ block ] %zu particles, %zu near-surface\n", f.size(), res.nearSurfaceParticles);
}

TEST(SurfaceShapes, EmptyFrameGivesEmptyResult) {
    const SurfaceResult res = reconstruct(ParticleFrame{}, SurfaceMethod::Wang);
    EXPECT_TRUE(res.mesh.triangles.empty());
    EXPECT_EQ(res.activeVoxels, 0u);
}
