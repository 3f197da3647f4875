// The optimised per-leaf rasteriser against the naive reference (a brute-force sum of splats).
#include "support/Lattice.h"
#include "core/Errors.h"
#include "surface/MeshSmoothing.h"
#include "vdb/MeshField.h"
#include "vdb/MeshLevelSet.h"
#include "vdb/RasteriseField.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

using namespace aniso;

namespace {
ResolvedSettings defaults(SurfaceMethod m, double r) {
    SurfaceSettings s;
    s.method = m;
    return resolveSettings(s, r);
}

/// A lattice ball of `radiusInSpacings` spacings (2 r) on `cells` cells a side, every particle
/// moved by up to `jitter` r along each axis.
ParticleFrame jitteredBall(double r, int cells, double radiusInSpacings, double jitter, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-jitter * r, jitter * r);
    ParticleFrame f =
        shapes::latticeFrame(r, cells, [&](const Vec3d& p) { return p.norm() < radiusInSpacings * 2 * r; });
    for (auto& p : f.position) p += Vec3d(u(rng), u(rng), u(rng));
    return f;
}

/// The meshes of two fields at `iso`: the same triangles, the same vertex bits. Returns the mesh of b.
TriangleMesh expectSameMesh(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b, double iso) {
    const TriangleMesh ma = meshIsoSurface(a, iso, 0.0), mb = meshIsoSurface(b, iso, 0.0);
    EXPECT_GT(ma.triangles.size(), 1000u);
    EXPECT_EQ(ma.vertices.size(), mb.vertices.size());
    EXPECT_EQ(ma.triangles, mb.triangles);
    for (std::size_t i = 0; i < std::min(ma.vertices.size(), mb.vertices.size()); ++i)
        if (ma.vertices[i] != mb.vertices[i]) {
            ADD_FAILURE() << "vertex " << i << " differs";
            break;
        }
    return mb;
}
}  // namespace

TEST(Rasterise, MatchesNaiveReference) {
    openvdb::initialize();
    const double r = 0.025;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> jitter(-0.3 * r, 0.3 * r);
    ParticleFrame f = shapes::latticeFrame(r, 6, [&](const Vec3d& p) { return p.norm() < 10 * r; });
    for (auto& p : f.position) p += Vec3d(jitter(rng), jitter(rng), jitter(rng));
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
        const ResolvedSettings s = defaults(m, r);
        StageTimer t;
        const FieldSplats splats = buildFieldSplats(f, s, t);
        const auto grid = rasteriseField(splats, {s.voxelSize, s.maxVoxels});
        auto acc = grid->getConstAccessor();
        std::uniform_int_distribution<int> u(-30, 30);
        double maxErr = 0;
        for (int k = 0; k < 2000; ++k) {
            const openvdb::Coord ijk(u(rng), u(rng), u(rng));
            const double ref = evaluateField(splats, Vec3d(ijk.x(), ijk.y(), ijk.z()) * s.voxelSize);
            maxErr = std::max(maxErr, std::fabs(double(acc.getValue(ijk)) - ref));
            if (ref > 1e-6) { EXPECT_TRUE(acc.isValueOn(ijk)); }
        }
        EXPECT_LT(maxErr, 1e-4) << methodName(m);
    }
}

// Two droplets far apart allocate two small patches of voxels, not the box between them.
TEST(Rasterise, MemoryFollowsTheFluid) {
    openvdb::initialize();
    const double r = 0.025;
    ParticleFrame a = shapes::latticeFrame(r, 3, [&](const Vec3d& p) { return p.norm() < 3 * 2 * r; });
    const ParticleFrame b = shapes::latticeFrame(r, 3, [&](const Vec3d& p) { return p.norm() < 3 * 2 * r; },
                                                  Vec3d(50, 30, -20));
    const std::size_t one = a.size();
    a.position.insert(a.position.end(), b.position.begin(), b.position.end());
    const ResolvedSettings s = defaults(SurfaceMethod::Wang, r);
    StageTimer t;
    const auto grid = rasteriseField(buildFieldSplats(a, s, t), {s.voxelSize, s.maxVoxels});
    // Each droplet spans about (2 * (6r + h)) / voxel = 40 voxels: at most 6^3 leaves each.
    EXPECT_LE(grid->tree().leafCount(), 2u * 216u);
    EXPECT_GT(one, 50u);
    // The box between them would need (50 / 0.0125)^3 / 512 leaves.
    EXPECT_LT(grid->memUsage(), std::size_t(64) << 20);
}

TEST(Rasterise, RefusesTooManyVoxels) {
    openvdb::initialize();
    const double r = 0.025;
    const ParticleFrame f = shapes::paperCube(r);
    ResolvedSettings s = defaults(SurfaceMethod::Isotropic, r);
    s.maxVoxels = 1e5;
    StageTimer t;
    EXPECT_THROW(rasteriseField(buildFieldSplats(f, s, t), {s.voxelSize, s.maxVoxels}), MemoryLimitError);  // exit 4: not enough memory
}

// Issue 17 item 12: the guard printed "263544722538.000000 leaf visits".
TEST(Rasterise, LeafVisitGuardPrintsWholeCounts) {
    openvdb::initialize();
    const double r = 0.025;
    const ParticleFrame f = shapes::paperCube(r);
    ResolvedSettings s = defaults(SurfaceMethod::Isotropic, r);
    s.voxelSize = 0.02 * r;  // kernels hundreds of leaves wide
    s.maxVoxels = 1e5;       // limit of 1e6 visits
    StageTimer t;
    try {
        rasteriseField(buildFieldSplats(f, s, t), {s.voxelSize, s.maxVoxels});
        ADD_FAILURE() << "no MemoryLimitError";
    } catch (const MemoryLimitError& e) {  // exit 4: the machine is too small, not the command wrong
        const std::string msg = e.what();
        EXPECT_NE(msg.find(" leaf visits (limit 1e+06"), std::string::npos) << msg;
        EXPECT_EQ(msg.find(".000000 leaf"), std::string::npos) << msg;
    }
}

// Wang's deep-interior leaves become tiles: fewer voxels evaluated, the same mesh.
TEST(Rasterise, InteriorTilesLeaveTheMeshUnchanged) {
    openvdb::initialize();
    const double r = 0.025;
    const ParticleFrame f = jitteredBall(r, 14, 13.5, 0.1, 9);
    const ResolvedSettings s = defaults(SurfaceMethod::Wang, r);
    StageTimer t;
    const FieldSplats splats = buildFieldSplats(f, s, t);
    RasteriseOptions plain{s.voxelSize, s.maxVoxels};
    RasteriseOptions tiled = plain;
    tiled.interiorTileAbove = 1.5 * s.isoValue;
    const auto a = rasteriseField(splats, plain), b = rasteriseField(splats, tiled);
    EXPECT_GT(b->tree().activeTileCount(), 10u);
    EXPECT_LT(b->tree().leafCount(), a->tree().leafCount());
    const TriangleMesh mb = expectSameMesh(*a, *b, s.isoValue);
    std::printf("[ tiles ] %zu particles: %zu leaves -> %zu leaves + %zu tiles, same %zu triangles\n", f.size(),
                std::size_t(a->tree().leafCount()), std::size_t(b->tree().leafCount()),
                std::size_t(b->tree().activeTileCount()), mb.triangles.size());
}

namespace {

/// The row codes this processor runs: scalar, the fastest, and SSE2 / AVX2 where usable.
std::vector<RowCode> usableRowCodes() {
    std::vector<RowCode> codes = {RowCode::Scalar, RowCode::Fastest};
    for (RowCode c : {RowCode::Sse2, RowCode::Avx2})
        if (usableRowCode(c) == c) codes.push_back(c);
    return codes;
}

/// Every grid of `grids` has the first one's active voxels and tiles with the same bits.
void expectTheSameBits(const std::vector<openvdb::FloatGrid::Ptr>& grids) {
    for (std::size_t g = 1; g < grids.size(); ++g) {
        ASSERT_EQ(grids[g]->activeVoxelCount(), grids[0]->activeVoxelCount());
        ASSERT_EQ(grids[g]->tree().activeTileCount(), grids[0]->tree().activeTileCount());
        auto acc = grids[g]->getConstAccessor();
        std::size_t compared = 0;
        for (auto it = grids[0]->cbeginValueOn(); it; ++it, ++compared)
            ASSERT_EQ(acc.getValue(it.getCoord()), *it) << "version " << g << " at " << it.getCoord();
        EXPECT_GT(compared, 10000u);
    }
}

}  // namespace

// The rasteriser's row code exists in scalar, SSE2 and AVX2 versions (SSE2 on x86-64, AVX2 where
// the processor has it; RasteriseOptions::simdRows picks one): the same arithmetic, so the same
// bits, for kernels and constant splats.
TEST(Rasterise, SimdVersionsGiveTheSameBits) {
    openvdb::initialize();
    const double r = 0.025;
    const ParticleFrame f = jitteredBall(r, 9, 8.5, 0.4, 5);
    const ResolvedSettings s = defaults(SurfaceMethod::Wang, r);
    StageTimer t;
    const FieldSplats splats = buildFieldSplats(f, s, t);
    ASSERT_GT(splats.interior, 0u);
    ASSERT_GT(splats.nearSurface, 0u);
    std::vector<openvdb::FloatGrid::Ptr> grids;
    for (const RowCode code : usableRowCodes()) {
        RasteriseOptions o{s.voxelSize, s.maxVoxels};
        o.simdRows = code;
        grids.push_back(rasteriseField(splats, o));
    }
    expectTheSameBits(grids);
}

// The same with Wang's settled rows skipped and deep-interior tiles (rasteriseOptions of the
// Wang settings): the AVX2 version adds a splat's slices in one loop (rows by their settled bit,
// rows of a range that miss the ellipsoid add +0), the others gather the rows first.
TEST(Rasterise, SimdVersionsGiveTheSameBitsWithSettledRows) {
    openvdb::initialize();
    const double r = 0.025;
    const ParticleFrame f = jitteredBall(r, 14, 13.5, 0.2, 11);
    const ResolvedSettings s = defaults(SurfaceMethod::Wang, r);
    StageTimer t;
    const FieldSplats splats = buildFieldSplats(f, s, t);
    ASSERT_GT(splats.interior, 0u);
    std::vector<openvdb::FloatGrid::Ptr> grids;
    RasteriseOptions o = rasteriseOptions(s);
    ASSERT_TRUE(std::isfinite(o.skipSettledAbove));
    for (const RowCode code : usableRowCodes()) {
        o.simdRows = code;
        grids.push_back(rasteriseField(splats, o));
    }
    expectTheSameBits(grids);
    // rows were skipped: without them (scalar) some voxels get more
    o.simdRows = RowCode::Scalar;
    o.skipSettledAbove = std::numeric_limits<double>::infinity();
    const openvdb::FloatGrid::Ptr all = rasteriseField(splats, o);
    auto acc = all->getConstAccessor();
    std::size_t higher = 0;
    for (auto it = grids[0]->cbeginValueOn(); it; ++it)
        if (!it.isTileValue()) higher += acc.getValue(it.getCoord()) > *it;
    EXPECT_GT(higher, 1000u);
}

// Wang's settled rows: where the L/N fill alone puts a voxel and its 26 neighbours above iso,
// the kernels skip the voxel's row. Such voxels only get lower values (still above iso); the
// mesh and the narrow-band level set are the same, bit for bit.
TEST(Rasterise, SettledRowsLeaveTheSurfaceUnchanged) {
    openvdb::initialize();
    const double r = 0.025;
    const ParticleFrame f = jitteredBall(r, 14, 13.5, 0.2, 11);
    const ResolvedSettings s = defaults(SurfaceMethod::Wang, r);
    StageTimer t;
    const FieldSplats splats = buildFieldSplats(f, s, t);
    RasteriseOptions plain{s.voxelSize, s.maxVoxels};
    plain.interiorTileAbove = 1.5 * s.isoValue;
    RasteriseOptions settled = plain;
    settled.skipSettledAbove = s.isoValue;
    const auto a = rasteriseField(splats, plain), b = rasteriseField(splats, settled);
    // Every voxel of b is a voxel of a with at most a's value; lower only above iso. A leaf
    // settled whole is a tile of b (any value above iso).
    auto acc = a->getConstAccessor();
    std::size_t lower = 0, voxels = 0;
    for (auto it = b->cbeginValueOn(); it; ++it) {
        const float va = acc.getValue(it.getCoord()), vb = *it;
        if (it.isTileValue()) {
            ASSERT_GT(vb, float(s.isoValue)) << it.getCoord();
            continue;
        }
        ++voxels;
        ASSERT_LE(vb, va) << it.getCoord();
        if (vb < va) {
            ++lower;
            ASSERT_GT(vb, float(s.isoValue)) << it.getCoord();
        }
    }
    EXPECT_GT(lower, voxels / 20) << "rows were skipped";
    const TriangleMesh mb = expectSameMesh(*a, *b, s.isoValue);
    auto levelSet = [&](const openvdb::FloatGrid& fog) {
        TriangleMesh m = meshIsoSurfaceInIndexSpace(fog, s.isoValue, 0.0, openvdb::Coord(0, 0, 0));
        computeVertexNormals(m);
        return meshToSurfaceLevelSet(m, openvdb::Coord(0, 0, 0), fog, s.isoValue, s.halfWidthVoxels);
    };
    const auto la = levelSet(*a), lb = levelSet(*b);
    ASSERT_EQ(la->activeVoxelCount(), lb->activeVoxelCount());
    auto lacc = lb->getConstAccessor();
    for (auto it = la->cbeginValueOn(); it; ++it) ASSERT_EQ(lacc.getValue(it.getCoord()), *it) << it.getCoord();
    std::printf("[ settled ] %zu particles: %zu of %zu voxels left at the fill (above iso), same %zu triangles\n",
                f.size(), lower, voxels, mb.triangles.size());
}
