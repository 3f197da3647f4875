// A mesh appended piece by piece to scratch files on disk and read back a range at a time
// (io/MeshSource.h): the merged mesh of a tiled frame (vdb/TiledSurface.h) is written to its
// .obj without being held whole in memory.
//
//   MeshSpill spill("out/fluid.0042.obj");        // scratch files beside the output
//   spill.append(piece);                           // per tile: its new vertices, normals, triangles
//   spill.finish(origin, toWorld);                 // once: how the stored vertices become world units
//   writeObj(spill, "out/fluid.0042.obj");         // the bytes writeObj(TriangleMesh) writes
//
// The scratch files are AtomicFile temporaries (io/AtomicFile.h) beside `besidePath`, never
// committed: removed when the spill is destroyed (removeStaleTemporaries() after a crash).
#pragma once

#include "io/MeshSource.h"
#include "surface/Mesh.h"

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace aniso {

class AtomicFile;

class MeshSpill : public MeshSource {
public:
    /// Converts n stored vertices in place to world units relative to origin().
    using ToWorld = std::function<void(Eigen::Vector3f* vertices, std::size_t n)>;

    /// Creates the scratch files beside `besidePath` (an output path). Throws OutputError.
    explicit MeshSpill(const std::string& besidePath);
    ~MeshSpill() override;
    MeshSpill(const MeshSpill&) = delete;
    MeshSpill& operator=(const MeshSpill&) = delete;

    /// Appends piece.vertices and piece.normals (none, or one a vertex, in every piece alike) and
    /// piece.triangles, whose indices count the vertices of all pieces (the first piece's are
    /// 0 ..). Velocities are not kept. Throws OutputError (disk full), std::logic_error after finish().
    void append(const TriangleMesh& piece);
    /// The component-wise least and greatest stored vertex (zero without vertices), as appended.
    const Eigen::Vector3f& lowest() const { return mLowest; }
    const Eigen::Vector3f& highest() const { return mHighest; }
    /// Ends the appends: `origin` is origin(), `toWorld` applied to every range of vertices read.
    void finish(const Eigen::Vector3d& origin, ToWorld toWorld);
    bool finished() const { return mFinished; }

    std::size_t vertexCount() const override { return mVertices; }
    std::size_t triangleCount() const override { return mTriangles; }
    bool hasNormals() const override { return mNormals > 0; }
    Eigen::Vector3d origin() const override { return mOrigin; }
    std::size_t maxRange() const override { return kMaxRange; }
    /// These read from disk (at most maxRange() elements a call). Throw OutputError.
    const Eigen::Vector3f* vertices(std::size_t begin, std::size_t end) const override;
    const Eigen::Vector3f* normals(std::size_t begin, std::size_t end) const override;
    const std::array<std::uint32_t, 3>* triangles(std::size_t begin, std::size_t end) const override;

private:
    static constexpr std::size_t kMaxRange = std::size_t(1) << 18;  ///< elements a read: 3 MiB of vertices
    struct Scratch;
    std::unique_ptr<Scratch> mVertexFile, mNormalFile, mTriangleFile;
    std::size_t mVertices = 0, mNormals = 0, mTriangles = 0;
    Eigen::Vector3f mLowest = Eigen::Vector3f::Zero(), mHighest = Eigen::Vector3f::Zero();
    Eigen::Vector3d mOrigin = Eigen::Vector3d::Zero();
    ToWorld mToWorld;
    bool mFinished = false;
    mutable std::vector<Eigen::Vector3f> mVertexBuffer, mNormalBuffer;
    mutable std::vector<std::array<std::uint32_t, 3>> mTriangleBuffer;
};

}  // namespace aniso
