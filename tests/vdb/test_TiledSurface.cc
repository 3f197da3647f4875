// Tiled == untiled: reconstructSurfaceTiled (vdb/TiledSurface.h) against reconstructSurface on
// a sphere, a box and a real frame, for 2, 8 and 27 tiles: the grids' topology and buffers byte
// for byte, the mesh closed, manifold, without duplicated vertices and equal to the untiled mesh
// (vertices and triangles as sets; the measure is the largest distance from a tiled vertex to the
// nearest untiled one, printed, required to be 0).
#include "core/Errors.h"
#include "formats/ParticleFileReader.h"
#include "support/Lattice.h"
#include "support/MeshMetrics.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/TiledSurface.h"
#include "support/GridBytes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

using namespace aniso;

namespace {

template <typename GridPtr>
void expectSameGrid(const GridPtr& untiled, const GridPtr& tiled, const std::string& what) {
    ASSERT_EQ(bool(untiled), bool(tiled)) << what;
    if (!untiled) return;
    EXPECT_EQ(untiled->activeVoxelCount(), tiled->activeVoxelCount()) << what;
    EXPECT_EQ(untiled->tree().leafCount(), tiled->tree().leafCount()) << what;
    EXPECT_TRUE(treeBytes(*untiled) == treeBytes(*tiled)) << what << ": tree bytes differ";
}

using Key = std::array<std::uint32_t, 3>;
Key bits(const Vec3f& v) {
    Key k;
    std::memcpy(k.data(), v.data(), sizeof k);
    return k;
}

/// Triangles as vertex bit triples, rotated to start at the smallest (orientation kept), sorted.
std::vector<std::array<Key, 3>> triangleSet(const TriangleMesh& m) {
    std::vector<std::array<Key, 3>> out;
    for (const auto& t : m.triangles) {
        std::array<Key, 3> k{bits(m.vertices[t[0]]), bits(m.vertices[t[1]]), bits(m.vertices[t[2]])};
        const int first = int(std::min_element(k.begin(), k.end()) - k.begin());
        std::rotate(k.begin(), k.begin() + first, k.end());
        out.push_back(k);
    }
    std::sort(out.begin(), out.end());
    return out;
}

/// The largest distance from a vertex of `a` to the nearest vertex of `b` (brute force over a sort by x).
double maxVertexDistance(const TriangleMesh& a, const TriangleMesh& b) {
    std::vector<Vec3f> sb = b.vertices;
    std::sort(sb.begin(), sb.end(), [](const Vec3f& p, const Vec3f& q) { return p.x() < q.x(); });
    double worst = 0;
    for (const Vec3f& p : a.vertices) {
        double best = 1e300;
        auto it = std::lower_bound(sb.begin(), sb.end(), p, [](const Vec3f& q, const Vec3f& v) { return q.x() < v.x(); });
        for (auto j = it; j != sb.end() && double(j->x() - p.x()) < best; ++j) best = std::min(best, double((*j - p).norm()));
        for (auto j = it; j != sb.begin() && double(p.x() - (j - 1)->x()) < best; --j)
            best = std::min(best, double((*(j - 1) - p).norm()));
        worst = std::max(worst, best);
    }
    return worst;
}

void expectSameSurface(const ParticleFrame& f, const ResolvedSettings& s, const std::string& name) {
    StageTimer t0;
    const SurfaceResult untiled = reconstructSurface(f, s, t0);
    ASSERT_TRUE(shapes::isClosedManifold(untiled.mesh)) << name;
    for (const auto& n : {std::array<int, 3>{2, 1, 1}, std::array<int, 3>{2, 2, 2}, std::array<int, 3>{3, 3, 3}}) {
        const std::string what = name + " " + std::to_string(n[0] * n[1] * n[2]) + " tiles";
        TileCounts counts;
        counts.n = n;
        StageTimer t1;
        std::vector<TileReport> reports;
        const SurfaceResult tiled = reconstructSurfaceTiled(f, s, counts, t1, &reports);
        ASSERT_EQ(reports.size(), std::size_t(n[0] * n[1] * n[2]));
        std::size_t own = 0;
        for (const TileReport& r : reports) own += r.ownParticles;
        EXPECT_EQ(own, f.size()) << what << ": every particle in one box";
        expectSameGrid(untiled.grids->density, tiled.grids->density, what + " density");
        expectSameGrid(untiled.grids->surface, tiled.grids->surface, what + " surface");
        expectSameGrid(untiled.grids->velocity, tiled.grids->velocity, what + " v");
        EXPECT_EQ(untiled.nearSurfaceParticles, tiled.nearSurfaceParticles) << what;
        EXPECT_EQ(untiled.activeVoxels, tiled.activeVoxels) << what;

        const TriangleMesh& m = tiled.mesh;
        EXPECT_TRUE(shapes::isClosedManifold(m)) << what << ": cracks at the tile faces";
        std::vector<Key> keys;
        for (const Vec3f& v : m.vertices) keys.push_back(bits(v));
        std::sort(keys.begin(), keys.end());
        EXPECT_TRUE(std::adjacent_find(keys.begin(), keys.end()) == keys.end()) << what << ": duplicated vertices";
        EXPECT_EQ(m.origin, untiled.mesh.origin) << what;
        EXPECT_EQ(m.vertices.size(), untiled.mesh.vertices.size()) << what;
        EXPECT_EQ(m.triangles.size(), untiled.mesh.triangles.size()) << what;
        const double d = std::max(maxVertexDistance(m, untiled.mesh), maxVertexDistance(untiled.mesh, m));
        std::printf("[ tiles ] %s: %zu vertices, max distance to the untiled mesh %.3g voxels\n", what.c_str(),
                    m.vertices.size(), d / s.voxelSize);
        EXPECT_EQ(d, 0.0) << what;
        EXPECT_TRUE(triangleSet(m) == triangleSet(untiled.mesh)) << what << ": triangles differ";
        // Vertex velocities: the same value at the same vertex.
        ASSERT_EQ(m.velocities.size(), untiled.mesh.velocities.size()) << what;
        std::vector<std::pair<Key, Key>> va, vb;
        for (std::size_t i = 0; i < m.velocities.size(); ++i) va.push_back({bits(m.vertices[i]), bits(m.velocities[i])});
        for (std::size_t i = 0; i < untiled.mesh.velocities.size(); ++i)
            vb.push_back({bits(untiled.mesh.vertices[i]), bits(untiled.mesh.velocities[i])});
        std::sort(va.begin(), va.end());
        std::sort(vb.begin(), vb.end());
        EXPECT_TRUE(va == vb) << what << ": vertex velocities differ";
    }
}

/// A rigid rotation about the z axis through `centre` as the particles' velocity.
void spin(ParticleFrame& f, const Vec3d& centre) {
    f.velocity.clear();
    for (const Vec3d& p : f.position) f.velocity.push_back(Vec3f(float(-(p.y() - centre.y())), float(p.x() - centre.x()), 0.5f));
}

ResolvedSettings settingsFor(double radius, SurfaceMethod method, double voxelRadii) {
    SurfaceSettings s;
    s.method = method;
    s.particleRadius = radius;
    s.voxelSize = Length{voxelRadii, true};
    return resolveSettings(s, radius);
}

}  // namespace

TEST(TiledSurface, SphereTiledIsUntiled) {
    ParticleFrame f = shapes::paperSphere(0.05, Vec3d(0.013, -0.021, 0.007));
    spin(f, Vec3d::Zero());
    expectSameSurface(f, settingsFor(0.05, SurfaceMethod::Wang, 0.5), "sphere wang");
}

TEST(TiledSurface, BoxTiledIsUntiled) {
    ParticleFrame f = shapes::paperCube(0.05, Vec3d(-0.2, 0.1, 0.3));
    spin(f, Vec3d(0, 0.3, 0));
    expectSameSurface(f, settingsFor(0.05, SurfaceMethod::Wang, 0.5), "box wang");
    expectSameSurface(f, settingsFor(0.05, SurfaceMethod::YuTurk, 0.5), "box yu-turk");
    expectSameSurface(f, settingsFor(0.05, SurfaceMethod::Isotropic, 0.5), "box isotropic");
}

TEST(TiledSurface, RealFrameTiledIsUntiled) {
    ParticleFrame f = readParticleFile(std::string(ANISO_TEST_DATA_DIR) + "/external/dam_break_frame_9_6859_particles.bgeo");
    spin(f, Vec3d::Zero());
    expectSameSurface(f, settingsFor(0.025, SurfaceMethod::Wang, 0.75), "dam_break f9");
}

TEST(TiledSurface, RefusesZhuBridson) {
    const ParticleFrame f = shapes::paperCube(0.05);
    StageTimer t;
    TileCounts c;
    c.n = {2, 1, 1};
    EXPECT_THROW(reconstructSurfaceTiled(f, settingsFor(0.05, SurfaceMethod::ZhuBridson, 0.5), c, t), UsageError);
}
