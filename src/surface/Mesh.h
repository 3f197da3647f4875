// A triangle mesh in world units, as produced by the mesher and written to OBJ.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace aniso {

struct TriangleMesh {
    std::vector<Eigen::Vector3f> vertices;  ///< world units
    std::vector<Eigen::Vector3f> normals;   ///< unit, outward; one per vertex
    std::vector<std::array<std::uint32_t, 3>> triangles;  ///< counter-clockwise seen from outside
    /// Per-vertex velocity, world units per second; empty when the particles have none.
    std::vector<Eigen::Vector3f> velocities;
};

/// Writes Wavefront OBJ (v, vn, f v//vn), atomically (temporary name, then rename).
/// An empty mesh writes a valid empty OBJ with a comment. Throws OutputError.
void writeObj(const TriangleMesh& mesh, const std::string& path);

/// Writes binary little-endian PLY: vertex x y z nx ny nz (and vx vy vz when the mesh has
/// velocities, world units per second), face vertex_indices (uchar count, uint indices),
/// atomically. Throws OutputError.
void writePly(const TriangleMesh& mesh, const std::string& path);

}  // namespace aniso
