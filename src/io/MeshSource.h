// A triangle mesh read a range at a time, so a writer (io/MeshWriter.h) can write a mesh that is
// not held whole in memory (io/MeshSpill.h: the merged mesh of a tiled frame, on disk).
#pragma once

#include "surface/Mesh.h"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace aniso {

/// The arrays of a TriangleMesh (surface/Mesh.h), read in ranges. A pointer returned by
/// vertices(), normals() or triangles() stays valid until the next call of that function.
class MeshSource {
public:
    virtual ~MeshSource() = default;
    virtual std::size_t vertexCount() const = 0;
    virtual std::size_t triangleCount() const = 0;
    /// Whether there is one normal a vertex (else none).
    virtual bool hasNormals() const = 0;
    /// TriangleMesh::origin: the world position the vertices are relative to, world units.
    virtual Eigen::Vector3d origin() const = 0;
    /// The most elements one call returns (a writer asks for ranges of at most this many).
    virtual std::size_t maxRange() const { return std::numeric_limits<std::size_t>::max(); }
    /// Vertices [begin, end), world units relative to origin().
    virtual const Eigen::Vector3f* vertices(std::size_t begin, std::size_t end) const = 0;
    /// Unit normals [begin, end) (only with hasNormals()).
    virtual const Eigen::Vector3f* normals(std::size_t begin, std::size_t end) const = 0;
    /// Triangles [begin, end): vertex indices, counter-clockwise seen from outside.
    virtual const std::array<std::uint32_t, 3>* triangles(std::size_t begin, std::size_t end) const = 0;
};

/// A TriangleMesh held in memory, as a MeshSource (one range: the whole arrays). Not owned.
class TriangleMeshSource : public MeshSource {
public:
    explicit TriangleMeshSource(const TriangleMesh& mesh) : mMesh(mesh) {}
    std::size_t vertexCount() const override { return mMesh.vertices.size(); }
    std::size_t triangleCount() const override { return mMesh.triangles.size(); }
    bool hasNormals() const override { return !mMesh.normals.empty(); }
    Eigen::Vector3d origin() const override { return mMesh.origin; }
    const Eigen::Vector3f* vertices(std::size_t begin, std::size_t) const override { return mMesh.vertices.data() + begin; }
    const Eigen::Vector3f* normals(std::size_t begin, std::size_t) const override { return mMesh.normals.data() + begin; }
    const std::array<std::uint32_t, 3>* triangles(std::size_t begin, std::size_t) const override {
        return mMesh.triangles.data() + begin;
    }

private:
    const TriangleMesh& mMesh;
};

}  // namespace aniso
