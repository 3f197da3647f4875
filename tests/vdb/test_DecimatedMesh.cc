// The decimation of the smoothed mesh (--decimate-error, surface/MeshDecimation.h) on a sphere
// and a box of particles: closed, oriented, edge-manifold, genus 0, normals outward, within an
// error bound of the analytic shape, fewer triangles than the uniform mesh; every survivor is a
// vertex of the undecimated mesh with its normal and velocity, in the same order; the same bytes
// for any thread count; the .vdb's level set unchanged.
#include "support/Lattice.h"
#include "support/MeshMetrics.h"
#include "core/CubicSpline.h"
#include "surface/MeshDecimation.h"
#include "vdb/ReconstructSurface.h"
#include "vdb/SurfaceGrids.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Count.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <set>
#include <string>
#include <vector>

using namespace aniso;

namespace {

constexpr double kR = 0.025;      // particle radius, world units (spacing 0.05)
constexpr double kVoxel = 0.5 * kR;  // the default voxel, world units

/// The whole pipeline (reconstructSurface of vdb/ReconstructSurface.h, where the decimation runs)
/// with the decimation bound `errorVoxels`; the level set when `levelSet`.
SurfaceResult reconstruct(const ParticleFrame& f, double errorVoxels, bool levelSet = false) {
    SurfaceSettings s;
    s.decimationErrorVoxels = errorVoxels;
    ReconstructOptions o;
    o.buildLevelSet = levelSet;
    o.tileWhenOverMemory = false;
    return reconstructSurface(f, resolveSettings(s, kR), o);
}

/// Every vertex of `small` (position, normal) is one of `full`'s, and they come in `full`'s order.
bool isOrderedSubset(const TriangleMesh& small, const TriangleMesh& full) {
    if (small.origin != full.origin || small.normals.size() != small.vertices.size()) return false;
    std::size_t j = 0;
    for (std::size_t i = 0; i < small.vertices.size(); ++i, ++j) {
        while (j < full.vertices.size() && small.vertices[i] != full.vertices[j]) ++j;
        if (j == full.vertices.size() || small.normals[i] != full.normals[j]) return false;
    }
    return true;
}

struct Checked {
    std::size_t triangles;
    double maxVertex, maxCentroid;  // distances to the shape, world units
};

/// The properties every decimated mesh of one blob must have; `sdf` the exact signed distance,
/// `normalOf(p)` the exact outward normal near p, or zero where it is not defined (near an edge).
/// `errorBound` (world units): the decimation's bound; the volume may change by at most twice
/// the bound times the area (the chords of a curved surface cut inside it: measured 1.0-1.5x on
/// the sphere).
Checked checkMesh(const TriangleMesh& m, const TriangleMesh& full, double errorBound,
                  const std::function<double(const Vec3d&)>& sdf, const std::function<Vec3d(const Vec3d&)>& normalOf,
                  const std::string& what) {
    EXPECT_TRUE(shapes::isClosedManifold(m)) << what;  // every edge twice, in opposite directions
    EXPECT_EQ(shapes::componentCount(m), 1) << what;
    EXPECT_EQ(shapes::eulerCharacteristic(m), 2) << what;  // genus 0, no pinched vertex
    const double volumeRatio = shapes::signedVolume(m) / shapes::signedVolume(full);  // > 0: counter-clockwise
    EXPECT_NEAR(volumeRatio, 1.0, 2 * errorBound * shapes::meshArea(full) / shapes::signedVolume(full)) << what;
    EXPECT_TRUE(isOrderedSubset(m, full)) << what;
    std::size_t inwardNormals = 0;
    double maxCentroid = 0, inwardArea = 0, area = 0;
    for (const auto& t : m.triangles) {
        const Vec3d a = m.worldVertex(t[0]), b = m.worldVertex(t[1]), c = m.worldVertex(t[2]);
        const Vec3d g = (a + b + c) / 3, n = normalOf(g);
        maxCentroid = std::max(maxCentroid, std::abs(sdf(g)));
        const Vec3d twiceArea = (b - a).cross(c - a);
        if (n.isZero()) continue;
        area += twiceArea.norm();
        if (twiceArea.dot(n) <= 0) inwardArea += twiceArea.norm();
    }
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
        if (m.normals[i].cast<double>().dot(normalOf(m.worldVertex(i))) < 0) ++inwardNormals;
    // A sliver may face inwards against the exact normal while it faces along its vertices'
    // normals (what the decimation checks): measured one of 24,000 triangles at 0.01 voxel.
    EXPECT_LE(inwardArea / area, 1e-4) << what;
    EXPECT_EQ(inwardNormals, 0u) << what;
    const auto d = shapes::vertexDistances(m, sdf);
    std::printf("[ decimate ] %-14s %6zu triangles (%.3f x): vertex rms %.3f r, max %.3f r; centroid max %.3f r; "
                "volume %.4f x; inward area %.5f %%\n", what.c_str(), m.triangles.size(),
                double(m.triangles.size()) / double(full.triangles.size()), d.rms / kR, d.max / kR, maxCentroid / kR,
                volumeRatio, 100 * inwardArea / area);
    return {m.triangles.size(), d.max, maxCentroid};
}

/// Decimates the sphere's or box's uniform mesh at each bound (voxels): checkMesh, the centroids
/// within the uniform mesh's largest vertex distance + `slack` x the bound; the counts, the
/// uniform mesh's first.
std::vector<std::size_t> checkBounds(const ParticleFrame& f, const char* shape, const std::vector<double>& bounds,
                                     double slack, const std::function<double(const Vec3d&)>& sdf,
                                     const std::function<Vec3d(const Vec3d&)>& normalOf) {
    const SurfaceResult full = reconstruct(f, 0);
    const double fullMax = shapes::vertexDistances(full.mesh, sdf).max;
    std::vector<std::size_t> triangles{full.mesh.triangles.size()};
    for (double e : bounds) {
        const std::string what = std::string(shape) + " " + std::to_string(e).substr(0, 4) + " vox";
        const SurfaceResult res = reconstruct(f, e);
        const Checked c = checkMesh(res.mesh, full.mesh, e * kVoxel, sdf, normalOf, what);
        EXPECT_LE(c.maxVertex, fullMax) << what;  // survivors are the uniform mesh's vertices
        EXPECT_LE(c.maxCentroid, fullMax + slack * e * kVoxel) << what;
        EXPECT_LE(c.triangles, triangles.front()) << what;
        triangles.push_back(c.triangles);
    }
    return triangles;
}

const double kSphereR0 = 8 * 2 * kR;
ParticleFrame sphere() { return shapes::jitteredLatticeFrame(kR, 9, [](const Vec3d& p) { return p.norm() <= kSphereR0; }, 3); }

}  // namespace

// The sphere: a closed genus-0 mesh with outward normals at every bound; the triangles' centres
// stay within the bound (with margin 1.5: the quadric bound is a mean over a vertex's planes, not
// a maximum) of the uniform mesh's error.
TEST(DecimatedMesh, SphereIsClosedManifoldOutwardAndNearTheSphere) {
    const ParticleFrame f = sphere();
    const double d = 2 * kR, volume = double(f.size()) * d * d * d;  // the particles' cells
    const double R = std::cbrt(3 * volume / (4 * kPi));
    const auto sdf = [&](const Vec3d& p) { return p.norm() - R; };
    const auto normal = [](const Vec3d& p) { return Vec3d(p.normalized()); };
    const std::vector<std::size_t> triangles = checkBounds(f, "sphere", {0.01, 0.1, 0.5, 1.0}, 1.5, sdf, normal);
    EXPECT_LT(triangles[1], triangles[0] * 3 / 4);  // measured 0.66 x at 0.01 voxel
    EXPECT_LT(triangles[2], triangles[0] / 10);     // 0.065 x at 0.1
    EXPECT_LT(triangles[3], triangles[2]);          // 0.013 x at 0.5
}

// The box (16 x 12 x 8 spacings): flat faces need few triangles; normals checked on the faces,
// 2 r or more from an edge.
TEST(DecimatedMesh, BoxIsClosedManifoldOutwardAndNearTheBox) {
    const Vec3d half = Vec3d(8, 6, 4) * 2 * kR;
    const ParticleFrame f = shapes::jitteredLatticeFrame(kR, 9, [&](const Vec3d& p) { return (p.cwiseAbs() - half).maxCoeff() <= 0; }, 5);
    const Vec3d b = half + Vec3d::Constant(kR);  // the cells' faces lie r beyond the outer particles
    const auto sdf = [&](const Vec3d& p) { return shapes::boxSignedDistance(p, b); };
    const auto normal = [&](const Vec3d& p) { return shapes::boxFaceNormal(p, b, 2 * kR); };  // 2 r from edges
    const std::vector<std::size_t> triangles = checkBounds(f, "box", {0.01, 0.1, 0.5, 1.0}, 1.5, sdf, normal);
    EXPECT_LT(triangles[2], triangles[0] / 10);  // measured 0.03 x at 0.1 voxel
}

// Velocities follow the vertices: each survivor keeps the velocity it had (here a function of its
// position, so a wrong remap shows), and the whole pipeline gives every vertex one.
TEST(DecimatedMesh, VelocitiesFollowTheVertices) {
    TriangleMesh full = reconstruct(sphere(), 0).mesh;
    const auto velocityAt = [](const Vec3f& p) { return Vec3f(3 * p.x() - p.y(), p.z() * p.z(), 1 + p.x()); };
    for (const Vec3f& p : full.vertices) full.velocities.push_back(velocityAt(p));
    TriangleMesh m = full;
    MeshDecimationSettings s;
    s.maxError = 0.5 * kVoxel;
    const MeshDecimationReport r = decimateMesh(m, s);
    EXPECT_LT(r.verticesAfter, r.verticesBefore);
    ASSERT_EQ(m.velocities.size(), m.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i) ASSERT_EQ(m.velocities[i], velocityAt(m.vertices[i])) << i;

    ParticleFrame f = sphere();
    const Vec3f v0(1.5f, -0.25f, 3.1f);
    f.velocity.assign(f.size(), v0);
    SurfaceSettings settings;
    settings.decimationErrorVoxels = 0.5;
    ReconstructOptions o;
    o.buildLevelSet = false;
    o.buildVelocities = true;
    const SurfaceResult res = reconstructSurface(f, resolveSettings(settings, kR), o);
    ASSERT_EQ(res.mesh.vertices.size(), m.vertices.size());
    ASSERT_EQ(res.mesh.velocities.size(), res.mesh.vertices.size());
    for (const Vec3f& v : res.mesh.velocities) ASSERT_EQ(v, v0);
}

// Off (0) leaves the mesh bit for bit as it was; the level set of a .vdb is the undecimated
// mesh's at any bound.
TEST(DecimatedMesh, OffIsIdentityAndTheLevelSetIsUnchanged) {
    const ParticleFrame f = sphere();
    TriangleMesh m = reconstruct(f, 0).mesh;
    const TriangleMesh before = m;
    decimateMesh(m, MeshDecimationSettings{});
    EXPECT_EQ(m.vertices, before.vertices);
    EXPECT_EQ(m.normals, before.normals);
    EXPECT_EQ(m.triangles, before.triangles);

    const SurfaceResult plain = reconstruct(f, 0, true), decimated = reconstruct(f, 1.0, true);
    ASSERT_TRUE(plain.grids->surface && decimated.grids->surface);
    EXPECT_LT(decimated.mesh.triangles.size(), plain.mesh.triangles.size());
    const auto& a = plain.grids->surface->tree();
    const auto& b = decimated.grids->surface->tree();
    ASSERT_EQ(a.activeVoxelCount(), b.activeVoxelCount());
    std::size_t differing = 0;
    for (auto it = a.cbeginValueOn(); it; ++it) differing += b.getValue(it.getCoord()) != *it;
    EXPECT_EQ(differing, 0u);
}

// The same bytes with 1 and 2 threads (the decimation runs in parallel over spatial cells, each
// cell's collapses in an order of its own; the mesh before it is the same for any thread count).
TEST(DecimatedMesh, SameForAnyThreadCount) {
    const ParticleFrame f = sphere();
    TriangleMesh one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = reconstruct(f, 0.5).mesh;
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = reconstruct(f, 0.5).mesh;
    }
    ASSERT_FALSE(one.triangles.empty());
    EXPECT_EQ(one.vertices, two.vertices);
    EXPECT_EQ(one.normals, two.normals);
    EXPECT_EQ(one.triangles, two.triangles);
}
