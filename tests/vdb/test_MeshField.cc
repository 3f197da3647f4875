// MeshField turns OpenVDB's VolumeToMesh point list and polygon pools into the mesh itself
// (without openvdb::tools::volumeToMesh's std::vector copies): its mesh must be exactly
// volumeToMesh's, every polygon reversed (counter-clockwise from outside), the triangles first,
// then two per quad, in volumeToMesh's order; for level sets and fog volumes, uniform and
// adaptive (which leaves triangles among the quads).
#include "vdb/MeshField.h"

#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <gtest/gtest.h>

#include <array>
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
