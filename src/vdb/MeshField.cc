#include "vdb/MeshField.h"

#include <Eigen/Geometry>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace aniso {

TriangleMesh meshIsoSurface(const openvdb::FloatGrid& grid, double isoValue, double adaptivity) {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(grid, points, tris, quads, isoValue, adaptivity);

    TriangleMesh mesh;
    mesh.vertices.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
        mesh.vertices[i] = Eigen::Vector3f(points[i].x(), points[i].y(), points[i].z());
    mesh.triangles.reserve(tris.size() + 2 * quads.size());
    // volumeToMesh takes inside from the grid class (below iso for GRID_LEVEL_SET, above for
    // any other class) and winds polygons clockwise seen from outside (Houdini's convention);
    // OBJ wants counter-clockwise, so every polygon is reversed.
    auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { mesh.triangles.push_back({a, c, b}); };
    for (const auto& t : tris) add(t[0], t[1], t[2]);
    for (const auto& q : quads) {
        add(q[0], q[1], q[2]);
        add(q[0], q[2], q[3]);
    }

    // Area-weighted vertex normals (serial over triangles: deterministic sums).
    std::vector<Eigen::Vector3d> acc(mesh.vertices.size(), Eigen::Vector3d::Zero());
    for (const auto& t : mesh.triangles) {
        const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                              c = mesh.vertices[t[2]].cast<double>();
        const Eigen::Vector3d n = (b - a).cross(c - a);  // |n| = 2 area
        for (auto v : t) acc[v] += n;
    }
    mesh.normals.resize(acc.size());
    for (std::size_t i = 0; i < acc.size(); ++i) {
        const double len = acc[i].norm();
        mesh.normals[i] = len > 0 ? (acc[i] / len).cast<float>() : Eigen::Vector3f(0, 0, 1);
    }
    return mesh;
}

openvdb::FloatGrid::Ptr meshToSurfaceLevelSet(const TriangleMesh& mesh, const openvdb::math::Transform& transform,
                                              double halfWidthVoxels) {
    std::vector<openvdb::Vec3s> points(mesh.vertices.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d w = mesh.vertices[i].cast<double>();
        const openvdb::Vec3d idx = transform.worldToIndex(openvdb::Vec3d(w.x(), w.y(), w.z()));
        points[i] = openvdb::Vec3s(float(idx.x()), float(idx.y()), float(idx.z()));  // index space
    }
    std::vector<openvdb::Vec3I> tris(mesh.triangles.size());
    for (std::size_t i = 0; i < tris.size(); ++i)
        tris[i] = openvdb::Vec3I(mesh.triangles[i][0], mesh.triangles[i][1], mesh.triangles[i][2]);
    std::vector<openvdb::Vec4I> quads;
    openvdb::FloatGrid::Ptr sdf;
    if (tris.empty()) {
        sdf = openvdb::createLevelSet<openvdb::FloatGrid>(transform.voxelSize()[0], float(halfWidthVoxels));
        sdf->setTransform(transform.copy());
    } else {
        openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(points, tris);
        sdf = openvdb::tools::meshToVolume<openvdb::FloatGrid>(adapter, transform, float(halfWidthVoxels),
                                                               float(halfWidthVoxels));
    }
    sdf->setGridClass(openvdb::GRID_LEVEL_SET);
    sdf->setName("surface");
    return sdf;
}

}  // namespace aniso
