// MeshField turns OpenVDB's VolumeToMesh point list and polygon pools into the mesh itself
// (without openvdb::tools::volumeToMesh's std::vector copies): its mesh must be exactly
// volumeToMesh's, every polygon reversed (counter-clockwise from outside), the triangles first,
// then two per quad, in volumeToMesh's order; for level sets and fog volumes, uniform and
// adaptive (which leaves triangles among the quads).
#include "vdb/MeshField.h"
#include "vdb/LeafMesher.h"

#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <memory>
#include <optional>
#include <cstdint>
#include <vector>

using namespace aniso;

namespace {

/// volumeToMesh's mesh of `grid` in its index space relative to `origin`, reversed and split as
/// MeshField documents.
TriangleMesh referenceMesh(const openvdb::FloatGrid& grid, double iso, double adaptivity, const openvdb::Coord& origin) {
    auto local = openvdb::math::Transform::createLinearTransform(1.0);
    local->postTranslate(-origin.asVec3d());
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*grid.copyReplacingMetadataAndTransform(grid, local), points, tris, quads, iso,
                                 adaptivity);
    TriangleMesh m;
    for (const auto& p : points) m.vertices.emplace_back(p.x(), p.y(), p.z());
    for (const auto& t : tris) m.triangles.push_back({t[0], t[2], t[1]});
    for (const auto& q : quads) {
        m.triangles.push_back({q[0], q[2], q[1]});
        m.triangles.push_back({q[0], q[3], q[2]});
    }
    return m;
}

void expectSameMesh(const openvdb::FloatGrid& grid, double iso, double adaptivity) {
    const openvdb::Coord origin = indexMeshOrigin(grid);
    const TriangleMesh ref = referenceMesh(grid, iso, adaptivity, origin);
    const TriangleMesh got = meshIsoSurfaceInIndexSpace(grid, iso, adaptivity, origin);
    ASSERT_GT(ref.triangles.size(), 100u);
    ASSERT_EQ(got.vertices.size(), ref.vertices.size());
    ASSERT_EQ(got.triangles.size(), ref.triangles.size());
    for (std::size_t i = 0; i < ref.vertices.size(); ++i) ASSERT_EQ(got.vertices[i], ref.vertices[i]) << "vertex " << i;
    for (std::size_t t = 0; t < ref.triangles.size(); ++t) ASSERT_EQ(got.triangles[t], ref.triangles[t]) << "triangle " << t;
}

openvdb::FloatGrid::Ptr sphere() {
    openvdb::initialize();
    // off the origin and not voxel-aligned: a grid of many leaves, hence many polygon pools
    return openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.3f, openvdb::Vec3f(2.1f, -0.7f, 5.3f), 0.05f);
}

}  // namespace

TEST(MeshField, LevelSetMeshIsVolumeToMeshReversedInItsOrder) {
    const auto grid = sphere();
    expectSameMesh(*grid, 0.0, 0.0);
}

TEST(MeshField, AdaptiveMeshKeepsVolumeToMeshTrianglesBeforeItsQuads) {
    const auto grid = sphere();
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*grid, points, tris, quads, 0.0, 0.3);
    ASSERT_GT(tris.size(), 0u);  // the case has triangles as well as quads
    ASSERT_GT(quads.size(), 0u);
    expectSameMesh(*grid, 0.0, 0.3);
}

TEST(MeshField, FogMeshIsVolumeToMeshReversedInItsOrder) {
    const auto grid = sphere();
    openvdb::tools::sdfToFogVolume(*grid);  // inside above iso
    expectSameMesh(*grid, 0.4, 0.0);
}

// The leaf mesher (vdb/LeafMesher.h) must give VolumeToMesh's mesh exactly (same vertices, same
// triangles, same order) wherever it accepts a grid, and decline (nullopt) where it does not
// model VolumeToMesh's rules; meshIsoSurfaceInIndexSpace is then still VolumeToMesh's mesh.
namespace {

/// A fog volume like the rasteriser's (vdb/RasteriseField.h): background 0, leaves whose voxels
/// are active where the field is positive (0 and inactive elsewhere), and, with `tiles`, every
/// leaf block whose voxels and one-voxel rim are all above `tileAbove` an active 8^3 tile of
/// the value at its centre. `field` takes index coordinates.
template <class Field>
openvdb::FloatGrid::Ptr fogOf(const openvdb::CoordBBox& box, const Field& field, bool tiles, float tileAbove) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto& tree = grid->tree();
    const openvdb::Coord lo = box.min() & ~7, hi = box.max();
    for (int bx = lo.x(); bx <= hi.x(); bx += 8)
        for (int by = lo.y(); by <= hi.y(); by += 8)
            for (int bz = lo.z(); bz <= hi.z(); bz += 8) {
                const openvdb::Coord o(bx, by, bz);
                bool deep = tiles, any = false;
                for (int x = -1; x <= 8 && deep; ++x)
                    for (int y = -1; y <= 8 && deep; ++y)
                        for (int z = -1; z <= 8 && deep; ++z) deep = field(o.offsetBy(x, y, z)) > tileAbove;
                if (deep) {
                    tree.addTile(1, o, field(o.offsetBy(4, 4, 4)), true);
                    continue;
                }
                auto leaf = std::make_unique<openvdb::FloatTree::LeafNodeType>(o, 0.0f, false);
                for (openvdb::Index i = 0; i < 512; ++i) {
                    const float v = field(leaf->offsetToGlobalCoord(i));
                    if (v > 0.0f) leaf->setValueOn(i, v), any = true;
                }
                if (any) tree.addLeaf(leaf.release());
            }
    return grid;
}

/// A ball of radius r voxels at c (index coordinates) with a bumpy, voxel-scale surface
/// (ambiguous cells and cells of 2-4 points): 1 - |p - c| / r plus a deterministic noise.
struct BumpyBall {
    openvdb::Vec3d c;
    double r, noise;
    float operator()(const openvdb::Coord& p) const {
        const openvdb::Vec3d d = p.asVec3d() - c;
        std::uint32_t h = std::uint32_t(p.x()) * 73856093u ^ std::uint32_t(p.y()) * 19349663u ^ std::uint32_t(p.z()) * 83492791u;
        h ^= h >> 13, h *= 0x5bd1e995u, h ^= h >> 15;
        return float(1.0 - d.length() / r + noise * (double(h & 0xFFFF) / 65535.0 - 0.5));
    }
};

void expectLeafMesherIsVolumeToMesh(const openvdb::FloatGrid& grid, double iso, const openvdb::Coord& origin) {
    const TriangleMesh ref = referenceMesh(grid, iso, 0.0, origin);
    const std::optional<TriangleMesh> got = meshLeavesUniform(grid, iso, origin);
    ASSERT_TRUE(got.has_value()) << "the leaf mesher declined the grid";
    ASSERT_GT(ref.triangles.size(), 100u);
    ASSERT_EQ(got->vertices.size(), ref.vertices.size());
    ASSERT_EQ(got->triangles.size(), ref.triangles.size());
    for (std::size_t i = 0; i < ref.vertices.size(); ++i) ASSERT_EQ(got->vertices[i], ref.vertices[i]) << "vertex " << i;
    for (std::size_t t = 0; t < ref.triangles.size(); ++t) ASSERT_EQ(got->triangles[t], ref.triangles[t]) << "triangle " << t;
}

}  // namespace

TEST(LeafMesher, LevelSetSphereIsVolumeToMesh) {
    const auto grid = sphere();
    expectLeafMesherIsVolumeToMesh(*grid, 0.0, indexMeshOrigin(*grid));
    expectLeafMesherIsVolumeToMesh(*grid, 0.02, openvdb::Coord(0));  // iso off the zero crossing
}

TEST(LeafMesher, FogSphereIsVolumeToMesh) {
    const auto grid = sphere();
    openvdb::tools::sdfToFogVolume(*grid);
    // sdfToFogVolume's interior is active tiles of every size: larger than a leaf, declined
    if (meshLeavesUniform(*grid, 0.4, openvdb::Coord(0))) expectLeafMesherIsVolumeToMesh(*grid, 0.4, openvdb::Coord(0));
    expectSameMesh(*grid, 0.4, 0.0);
}

TEST(LeafMesher, BoxIsVolumeToMesh) {
    openvdb::initialize();
    // faces between voxels and on leaf boundaries (x = 8, z = -16): cells straddling two to eight leaves
    const auto box = [](const openvdb::Coord& p) {
        const double dx = std::min(p.x() + 0.5 - -13.0, 8.0 - p.x()), dy = std::min(p.y() + 0.3 - -5.0, 21.7 - p.y()),
                     dz = std::min(p.z() - -16.0, 7.4 - p.z());
        return float(std::max(0.0, std::min({dx, dy, dz, 3.0})));
    };
    const auto grid = fogOf(openvdb::CoordBBox(openvdb::Coord(-20), openvdb::Coord(30)), box, false, 0.0f);
    expectLeafMesherIsVolumeToMesh(*grid, 0.5, openvdb::Coord(0));
    expectLeafMesherIsVolumeToMesh(*grid, 1.0, indexMeshOrigin(*grid));
}

TEST(LeafMesher, BumpyBallWithInteriorTilesIsVolumeToMesh) {
    const BumpyBall ball{openvdb::Vec3d(3.2, -7.9, 12.4), 27.0, 0.09};
    const auto grid = fogOf(openvdb::CoordBBox(openvdb::Coord(-32), openvdb::Coord(48)), ball, true, 0.15f);
    std::size_t tiles = 0;
    for (auto it = grid->tree().cbeginValueOn(); it; ++it) tiles += !it.isVoxelValue();
    ASSERT_GT(tiles, 10u);  // the case has interior tiles next to leaves
    expectLeafMesherIsVolumeToMesh(*grid, 0.1, indexMeshOrigin(*grid));
    expectLeafMesherIsVolumeToMesh(*grid, 0.25, openvdb::Coord(0));  // surface close to the tiles
}

TEST(LeafMesher, GridFarFromTheOriginIsVolumeToMesh) {
    const openvdb::Coord far(3000017, -2500003, 1999999);  // other root nodes, negative coordinates
    const BumpyBall ball{far.asVec3d() + openvdb::Vec3d(0.3, 0.6, -0.2), 20.0, 0.05};
    const auto grid = fogOf(openvdb::CoordBBox(far.offsetBy(-24), far.offsetBy(24)), ball, true, 0.4f);
    expectLeafMesherIsVolumeToMesh(*grid, 0.1, indexMeshOrigin(*grid));
}

TEST(LeafMesher, SameMeshForOneAndTwoThreads) {
    const BumpyBall ball{openvdb::Vec3d(0.5, 1.5, -2.5), 40.0, 0.1};
    const auto grid = fogOf(openvdb::CoordBBox(openvdb::Coord(-48), openvdb::Coord(48)), ball, true, 0.4f);
    const auto meshWith = [&](int threads) {
        tbb::task_arena arena(threads);
        std::optional<TriangleMesh> m;
        arena.execute([&] { m = meshLeavesUniform(*grid, 0.1, openvdb::Coord(0)); });
        return m;
    };
    const auto one = meshWith(1), two = meshWith(2);
    ASSERT_TRUE(one && two);
    ASSERT_GT(one->triangles.size(), 1000u);
    EXPECT_EQ(one->vertices, two->vertices);
    EXPECT_EQ(one->triangles, two->triangles);
}

TEST(LeafMesher, DeclinesWhatItDoesNotModelAndTheMeshStaysVolumeToMesh) {
    // two inactive voxels on either side of iso: VolumeToMesh skips their edge
    const BumpyBall ball{openvdb::Vec3d(0.5, 0.5, 0.5), 12.0, 0.0};
    auto grid = fogOf(openvdb::CoordBBox(openvdb::Coord(-16), openvdb::Coord(16)), ball, false, 0.0f);
    grid->tree().setValueOff(openvdb::Coord(0, 0, 0), 0.9f);
    grid->tree().setValueOff(openvdb::Coord(0, 0, 1), 0.0f);
    for (const openvdb::Coord& c : {openvdb::Coord(30, 30, 30), openvdb::Coord(30, 30, 31)}) grid->tree().setValueOff(c, 0.0f);
    grid->tree().setValueOff(openvdb::Coord(30, 30, 30), 0.9f);  // a lone inactive pair far out
    EXPECT_FALSE(meshLeavesUniform(*grid, 0.1, openvdb::Coord(0)).has_value());
    expectSameMesh(*grid, 0.1, 0.0);
    // an active tile of 128^3 voxels
    auto big = fogOf(openvdb::CoordBBox(openvdb::Coord(-16), openvdb::Coord(16)), ball, false, 0.0f);
    big->tree().addTile(2, openvdb::Coord(128, 0, 0), 0.8f, true);
    EXPECT_FALSE(meshLeavesUniform(*big, 0.1, openvdb::Coord(0)).has_value());
    expectSameMesh(*big, 0.1, 0.0);
}

TEST(LeafMesher, LoneActiveTilesAndAnEmptyGridAreVolumeToMesh) {
    openvdb::initialize();
    // active 8^3 tiles only, no leaf: VolumeToMesh meshes their faces against the background
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    for (const openvdb::Coord& o : {openvdb::Coord(0, 0, 0), openvdb::Coord(8, 0, 0), openvdb::Coord(-24, 16, 8)})
        grid->tree().addTile(1, o, 0.9f, true);
    const TriangleMesh ref = referenceMesh(*grid, 0.5, 0.0, openvdb::Coord(0));
    const std::optional<TriangleMesh> got = meshLeavesUniform(*grid, 0.5, openvdb::Coord(0));
    ASSERT_TRUE(got.has_value());
    ASSERT_GT(ref.triangles.size(), 100u);
    EXPECT_EQ(got->vertices, ref.vertices);
    EXPECT_EQ(got->triangles, ref.triangles);
    const auto empty = openvdb::FloatGrid::create(0.0f);
    const std::optional<TriangleMesh> none = meshLeavesUniform(*empty, 0.5, openvdb::Coord(0));
    ASSERT_TRUE(none.has_value());
    EXPECT_TRUE(none->vertices.empty() && none->triangles.empty());
}
