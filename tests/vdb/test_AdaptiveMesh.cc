// Adaptive meshes (--adaptivity, OpenVDB volumeToMesh's adaptivity, then the mesh smoothing) on a
// sphere and a box of particles: closed, oriented, edge- and vertex-manifold (genus 0), normals
// outward, within error bounds of the analytic shape, fewer triangles than the uniform mesh; the
// smoothing and the velocities work on them.
#include "support/Lattice.h"
#include "support/MeshMetrics.h"
#include "core/CubicSpline.h"
#include "surface/MeshSmoothing.h"
#include "vdb/SurfacePipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <initializer_list>
#include <random>
#include <set>
#include <string>
#include <vector>

using namespace aniso;

namespace {

constexpr double kR = 0.025;  // particle radius, world units (spacing 0.05)

SurfaceResult reconstruct(const ParticleFrame& f, double adaptivity) {
    SurfaceSettings s;
    s.adaptivity = adaptivity;
    StageTimer t;
    return reconstructSurface(f, resolveSettings(s, kR), t);
}

struct Checked {
    std::size_t triangles;
    double rms, max;        // vertex distances to the shape, world units
    double inwardArea;      // share of the area (where `normalOf` is defined) in triangles facing inwards
    std::size_t inwardNormals;  // vertex normals pointing inwards
};

/// The properties every adaptive mesh of one blob must have; `sdf` the exact signed distance,
/// `normalOf(p)` the exact outward normal near p, or zero where it is not defined (near an edge).
Checked checkMesh(const SurfaceResult& res, const std::function<double(const Vec3d&)>& sdf,
                  const std::function<Vec3d(const Vec3d&)>& normalOf, double volume, const std::string& what) {
    const TriangleMesh& m = res.mesh;
    EXPECT_TRUE(shapes::isClosedManifold(m)) << what;
    EXPECT_EQ(shapes::componentCount(m), 1) << what;
    EXPECT_EQ(shapes::eulerCharacteristic(m), 2) << what;  // a sphere: no handle, no pinched vertex
    EXPECT_NEAR(shapes::signedVolume(m) / volume, 1.0, 0.1) << what;  // > 0: counter-clockwise outside
    // No fixed vertex: the smoothing moved every one (VertexRings: fixed only at a boundary, a
    // non-manifold edge or a degenerate triangle).
    const VertexRings rings = buildVertexRings(m);
    EXPECT_EQ(std::count(rings.fixed.begin(), rings.fixed.end(), 1), 0) << what;
    double inward = 0, area = 0;
    for (const auto& t : m.triangles) {
        const Vec3d a = m.worldVertex(t[0]), b = m.worldVertex(t[1]), c = m.worldVertex(t[2]);
        const Vec3d n = normalOf((a + b + c) / 3), twiceArea = (b - a).cross(c - a);
        if (n.isZero()) continue;
        area += twiceArea.norm();
        if (twiceArea.dot(n) < 0) inward += twiceArea.norm();
    }
    EXPECT_EQ(m.normals.size(), m.vertices.size()) << what;
    if (m.normals.size() != m.vertices.size()) return {m.triangles.size(), 1e9, 1e9, 1, m.vertices.size()};
    std::size_t inwardNormals = 0;
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
        EXPECT_NEAR(m.normals[i].norm(), 1.0f, 1e-5f);
        if (m.normals[i].cast<double>().dot(normalOf(m.worldVertex(i))) < 0) ++inwardNormals;
    }
    const auto d = shapes::vertexDistances(m, sdf);
    std::printf("[ adaptive ] %-12s %6zu triangles: bias %+.3f r, rms %.3f r, max %.3f r, inward area %.4f %%, "
                "inward vertex normals %zu of %zu\n", what.c_str(), m.triangles.size(), d.mean / kR, d.rms / kR,
                d.max / kR, 100 * inward / area, inwardNormals, m.vertices.size());
    return {m.triangles.size(), d.rms, d.max, inward / area, inwardNormals};
}

}  // namespace

/// Bounds of the adaptive meshes' error, per adaptivity (measured on these particles with
/// margin: test output `[ adaptive ]`): RMS and max vertex distance in r, the share of the area
/// in inward-facing triangles. volumeToMesh's adaptive polygons fold here and there (0.01 % of
/// the sphere's area unsmoothed at A = 0.01) and the smoothing, whose umbrella operator counts
/// edges, not lengths, widens the folds (here 0.13 % at 0.01, 1.0 % at 0.05): the reason the default
/// is 0 (bench/adaptive_mesh.md).
/// The smooth (rendered) vertex normals point outwards at every vertex of the uniform mesh and
/// of the box's faces; on the adaptive spheres one vertex of 1,500-5,300 sits on such a fold
/// with its normal inwards (inwardNormals).
struct Bound {
    double adaptivity, rms, max, inwardArea;
    std::size_t inwardNormals;
};

/// checkMesh and the bounds for every adaptivity of `bounds`; the triangle counts, in order.
std::vector<std::size_t> checkAdaptivities(const ParticleFrame& f, const char* shape, std::initializer_list<Bound> bounds,
                                           const std::function<double(const Vec3d&)>& sdf,
                                           const std::function<Vec3d(const Vec3d&)>& normalOf, double volume) {
    std::vector<std::size_t> triangles;
    for (const Bound& b : bounds) {
        const std::string what = std::string(shape) + " A=" + std::to_string(b.adaptivity).substr(0, 4);
        const Checked c = checkMesh(reconstruct(f, b.adaptivity), sdf, normalOf, volume, what);
        EXPECT_LT(c.rms, b.rms * kR) << what;
        EXPECT_LT(c.max, b.max * kR) << what;
        EXPECT_LE(c.inwardArea, b.inwardArea) << what;
        EXPECT_LE(c.inwardNormals, b.inwardNormals) << what;
        triangles.push_back(c.triangles);
    }
    return triangles;
}

// The sphere: every adaptivity gives a closed genus-0 mesh with outward vertex normals, within
// the error bounds; higher adaptivity, fewer triangles.
TEST(AdaptiveMesh, SphereIsClosedManifoldOutwardAndNearTheSphere) {
    const double R0 = 8 * 2 * kR;
    const ParticleFrame f = shapes::jitteredLatticeFrame(kR, 9, [&](const Vec3d& p) { return p.norm() <= R0; }, 3);
    const double d = 2 * kR, volume = double(f.size()) * d * d * d;  // the particles' cells
    const double R = std::cbrt(3 * volume / (4 * kPi));
    const auto sdf = [&](const Vec3d& p) { return p.norm() - R; };
    const auto normal = [](const Vec3d& p) { return Vec3d(p.normalized()); };
    // measured: 0.16 / 0.56 r / 0; 0.32 / 0.84 r / 0.13 %; 0.38 / 1.10 r / 1.03 %; 0.46 / 1.68 r / 0.26 %
    const std::vector<std::size_t> triangles = checkAdaptivities(
        f, "sphere",
        {Bound{0.0, 0.25, 0.8, 0.0, 0}, Bound{0.01, 0.45, 1.2, 0.005, 1}, Bound{0.05, 0.55, 1.6, 0.02, 1},
         Bound{0.2, 0.65, 2.4, 0.01, 0}},
        sdf, normal, volume);
    for (std::size_t i = 1; i < triangles.size(); ++i) EXPECT_LT(triangles[i], triangles[i - 1]);
}

// The box (16 x 12 x 8 spacings): the same properties, normals checked on the faces (2 r or
// more from an edge: the kernels round the edges, about 0.8 r radius); the flat faces need few
// triangles, so the adaptive meshes stay as close as the uniform one (measured 0.10-0.19 r RMS).
TEST(AdaptiveMesh, BoxIsClosedManifoldOutwardAndNearTheBox) {
    const Vec3d half = Vec3d(8, 6, 4) * 2 * kR;
    const ParticleFrame f = shapes::jitteredLatticeFrame(kR, 9, [&](const Vec3d& p) { return (p.cwiseAbs() - half).maxCoeff() <= 0; }, 5);
    const double d = 2 * kR, volume = double(f.size()) * d * d * d;
    const Vec3d b = half + Vec3d::Constant(kR);  // the cells' faces lie r beyond the outer particles
    const auto sdf = [&](const Vec3d& p) { return shapes::boxSignedDistance(p, b); };
    const auto normal = [&](const Vec3d& p) { return shapes::boxFaceNormal(p, b, 2 * kR); };  // 2 r from edges
    // measured: 0.15 / 0.44 r / 0; 0.10 / 0.44 r / 0; 0.11 / 0.45 r / 0.003 %; 0.19 / 0.90 r / 0.31 %
    const std::vector<std::size_t> triangles = checkAdaptivities(
        f, "box",
        {Bound{0.0, 0.25, 0.7, 0.0, 0}, Bound{0.01, 0.25, 0.7, 0.001, 0}, Bound{0.05, 0.25, 0.7, 0.001, 0},
         Bound{0.2, 0.35, 1.3, 0.01, 0}},
        sdf, normal, volume);
    for (std::size_t i = 1; i < triangles.size(); ++i) EXPECT_LT(triangles[i], triangles[0] / 2);
}

// Velocities are sampled at the adaptive mesh's vertices as at the uniform one's: a translating
// block carries its velocity exactly at every vertex.
TEST(AdaptiveMesh, VelocitiesAtEveryVertex) {
    const double half = 6 * 2 * kR;
    ParticleFrame f = shapes::latticeFrame(kR, 7, [&](const Vec3d& p) { return p.cwiseAbs().maxCoeff() <= half; });
    const Vec3f v0(1.5f, -0.25f, 3.1f);  // world units per second
    f.velocity.assign(f.size(), v0);
    const SurfaceResult res = reconstruct(f, 0.2);
    ASSERT_FALSE(res.mesh.vertices.empty());
    ASSERT_EQ(res.mesh.velocities.size(), res.mesh.vertices.size());
    for (const Vec3f& v : res.mesh.velocities) ASSERT_EQ(v, v0);
}
