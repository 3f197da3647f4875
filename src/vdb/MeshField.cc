#include "vdb/MeshField.h"

#include "surface/MeshSmoothing.h"
#include "vdb/LeafMesher.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace aniso {

namespace {
/// volumeToMesh's polygons as triangles, in the world units of `grid`'s transform. Inside follows
/// the grid class (below iso for GRID_LEVEL_SET, above for any other class); volumeToMesh winds
/// polygons clockwise seen from outside (Houdini's convention) and OBJ wants counter-clockwise,
/// so every polygon is reversed. The mesher's point list and polygon pools are turned into the
/// mesh directly (the triangles of every pool, in pool order, then two per quad, in pool order:
/// the order of openvdb::tools::volumeToMesh's vectors), each freed once copied: no second
/// copy of the points and quads, and the pools are converted in parallel instead of OpenVDB's
/// serial copy.
TriangleMesh volumeTriangles(const openvdb::FloatGrid& grid, double isoValue, double adaptivity) {
    openvdb::tools::PointList points;
    openvdb::tools::PolygonPoolList pools;
    std::size_t pointCount = 0, poolCount = 0;
    {  // the mesher's work trees and flags are freed here, before the mesh is allocated
        openvdb::tools::VolumeToMesh mesher(isoValue, adaptivity);
        mesher(grid);
        pointCount = mesher.pointListSize();
        poolCount = mesher.polygonPoolListSize();
        points = std::move(mesher.pointList());
        pools = std::move(mesher.polygonPoolList());
    }
    TriangleMesh mesh;
    // In parallel, each element to its own place: the same mesh for any thread count.
    const auto each = [](std::size_t n, std::size_t grain, const auto& body) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
        });
    };
    mesh.vertices.resize(pointCount);
    each(pointCount, 1 << 14,
         [&](std::size_t i) { mesh.vertices[i] = Eigen::Vector3f(points[i].x(), points[i].y(), points[i].z()); });
    points.reset();
    // Where each pool's triangles and quads start: triangles first, then two per quad.
    std::vector<std::size_t> firstTriangle(poolCount + 1, 0), firstQuad(poolCount + 1, 0);
    for (std::size_t n = 0; n < poolCount; ++n) {
        firstTriangle[n + 1] = firstTriangle[n] + pools[n].numTriangles();
        firstQuad[n + 1] = firstQuad[n] + pools[n].numQuads();
    }
    const std::size_t triangleCount = firstTriangle[poolCount];
    mesh.triangles.resize(triangleCount + 2 * firstQuad[poolCount]);
    const auto reversed = [](std::uint32_t a, std::uint32_t b, std::uint32_t c) { return std::array<std::uint32_t, 3>{a, c, b}; };
    each(poolCount, 16, [&](std::size_t n) {
        openvdb::tools::PolygonPool& pool = pools[n];
        std::array<std::uint32_t, 3>* tri = mesh.triangles.data() + firstTriangle[n];
        for (std::size_t i = 0, m = pool.numTriangles(); i < m; ++i) {
            const openvdb::Vec3I& t = pool.triangle(i);
            tri[i] = reversed(t[0], t[1], t[2]);
        }
        std::array<std::uint32_t, 3>* quadTri = mesh.triangles.data() + triangleCount + 2 * firstQuad[n];
        for (std::size_t i = 0, m = pool.numQuads(); i < m; ++i) {
            const openvdb::Vec4I& q = pool.quad(i);
            quadTri[2 * i] = reversed(q[0], q[1], q[2]);
            quadTri[2 * i + 1] = reversed(q[0], q[2], q[3]);
        }
        pool.clearTriangles();
        pool.clearQuads();
    });
    return mesh;
}
}  // namespace

TriangleMesh meshIsoSurface(const openvdb::FloatGrid& grid, double isoValue, double adaptivity, bool withNormals) {
    // In index space relative to the grid's centre voxel, then to world units (and a local
    // origin far out): the one path the pipeline takes, exact wherever the grid lies.
    const openvdb::Coord origin = indexMeshOrigin(grid);
    TriangleMesh mesh = meshIsoSurfaceInIndexSpace(grid, isoValue, adaptivity, origin);
    indexMeshToWorld(mesh, grid.transform(), origin);
    if (withNormals) computeVertexNormals(mesh);  // parallel, deterministic
    return mesh;
}

openvdb::Coord indexMeshOrigin(const openvdb::FloatGrid& grid) {
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (box.empty()) return openvdb::Coord(0, 0, 0);
    openvdb::Coord c;
    for (int i = 0; i < 3; ++i) c[i] = int((std::int64_t(box.min()[i]) + std::int64_t(box.max()[i])) >> 1);
    return c;
}

openvdb::Coord particleMeshOrigin(const std::vector<Eigen::Vector3d>& positions, double voxel) {
    if (positions.empty()) return openvdb::Coord(0, 0, 0);
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<std::int64_t>::max(), hi[a] = std::numeric_limits<std::int64_t>::min();
    for (const Eigen::Vector3d& p : positions)
        for (int a = 0; a < 3; ++a) {
            const auto v = std::int64_t(std::floor(p[a] / voxel + 0.5));
            lo[a] = std::min(lo[a], v), hi[a] = std::max(hi[a], v);
        }
    return openvdb::Coord(int((lo[0] + hi[0]) >> 1), int((lo[1] + hi[1]) >> 1), int((lo[2] + hi[2]) >> 1));
}

TriangleMesh meshIsoSurfaceInIndexSpace(const openvdb::FloatGrid& grid, double isoValue, double adaptivity,
                                        const openvdb::Coord& origin) {
    // Adaptivity 0 (VolumeToMesh's uniform case, adaptivity <= 1e-7): the leaf mesher, the same
    // mesh for a fraction of the work, wherever it models the grid; VolumeToMesh otherwise.
    if (!(adaptivity > 1e-7))
        if (std::optional<TriangleMesh> mesh = meshLeavesUniform(grid, isoValue, origin)) return std::move(*mesh);
    auto local = openvdb::math::Transform::createLinearTransform(1.0);
    local->postTranslate(-origin.asVec3d());
    return volumeTriangles(*grid.copyReplacingMetadataAndTransform(grid, local), isoValue, adaptivity);
}

Eigen::Vector3d meshWorldShift(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const openvdb::math::Transform& transform,
                               const openvdb::Coord& origin) {
    // The world origin of the mesh (TriangleMesh::origin): zero when the mesh reaches within
    // twice its extent of the world origin (float32 world vertices are then as fine as local
    // ones), else the world position of `origin`, and the float vertices relative to it.
    const openvdb::Vec3d o = origin.asVec3d();
    const openvdb::Vec3d centre = transform.indexToWorld(o);
    const openvdb::Vec3d extentWorld = transform.indexToWorld(o + openvdb::Vec3d((hi - lo).maxCoeff())) - centre;
    const double extent = std::fabs(extentWorld.x()), farthest = std::max({std::fabs(centre.x()), std::fabs(centre.y()), std::fabs(centre.z())}) + extent;
    const bool local = farthest > 2 * extent + transform.voxelSize()[0];
    return local ? Eigen::Vector3d(centre.x(), centre.y(), centre.z()) : Eigen::Vector3d::Zero();
}

void indexVerticesToWorld(Eigen::Vector3f* vertices, std::size_t n, const openvdb::math::Transform& transform,
                          const openvdb::Coord& origin, const Eigen::Vector3d& shift) {
    const openvdb::Vec3d o = origin.asVec3d(), s(shift.x(), shift.y(), shift.z());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            Eigen::Vector3f& v = vertices[i];
            const openvdb::Vec3d p = transform.indexToWorld(o + openvdb::Vec3d(v.x(), v.y(), v.z())) - s;
            v = Eigen::Vector3f(float(p.x()), float(p.y()), float(p.z()));
        }
    });
}

Eigen::Vector3d meshWorldShift(const Eigen::Vector3f* vertices, std::size_t n, const openvdb::math::Transform& transform,
                               const openvdb::Coord& origin) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(0), hi = Eigen::Vector3f::Constant(0);
    if (n) lo = hi = vertices[0];
    for (std::size_t i = 0; i < n; ++i) lo = lo.cwiseMin(vertices[i]), hi = hi.cwiseMax(vertices[i]);
    return meshWorldShift(lo, hi, transform, origin);
}

void indexMeshToWorld(TriangleMesh& mesh, const openvdb::math::Transform& transform, const openvdb::Coord& origin) {
    mesh.origin = meshWorldShift(mesh.vertices.data(), mesh.vertices.size(), transform, origin);
    indexVerticesToWorld(mesh.vertices.data(), mesh.vertices.size(), transform, origin, mesh.origin);
}

}  // namespace aniso
