// A triangle mesh in world units, as produced by the mesher (written by io/MeshWriter.h).
// Vertices are float32 relative to a local origin (double): however far from the world origin
// the fluid lies, they keep float32's 2^-24 of the mesh's own extent.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace aniso {

struct TriangleMesh {
    /// World position of the local origin, world units: zero for a mesh near the world origin,
    /// else a whole number of voxels near the mesh's centre (MeshField.cc, indexMeshToWorld).
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3f> vertices;  ///< world units, relative to `origin`
    std::vector<Eigen::Vector3f> normals;   ///< unit, outward; one per vertex
    std::vector<std::array<std::uint32_t, 3>> triangles;  ///< counter-clockwise seen from outside
    /// Per-vertex velocity, world units per second; empty when the particles have none.
    std::vector<Eigen::Vector3f> velocities;

    /// Vertex i in world units (double): origin + vertices[i].
    Eigen::Vector3d worldVertex(std::size_t i) const { return origin + vertices[i].cast<double>(); }
};

}  // namespace aniso
