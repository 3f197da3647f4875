// The finished mesh handed to a consumer on a thread of its own (a program writes its .obj
// there) while the pipeline builds the level set and the velocities from the same arrays.
#pragma once

#include "io/MeshSource.h"
#include "vdb/MeshConsumer.h"

#include <Eigen/Core>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <thread>
#include <utility>

namespace aniso {

/// A mesh's arrays as a MeshSource, read in ranges of at most `maxRange` elements: not owned,
/// read only. (A writer's buffers follow its ranges: the OBJ writer's hold a few MB for ranges of
/// 65,536 lines, 42 MB for the whole arrays at once.)
class MeshArraysSource : public MeshSource {
public:
    MeshArraysSource(const Eigen::Vector3d& origin, const Eigen::Vector3f* vertices, const Eigen::Vector3f* normals,
                     std::size_t vertexCount, const std::array<std::uint32_t, 3>* triangles, std::size_t triangleCount,
                     std::size_t maxRange)
        : mOrigin(origin), mVertices(vertices), mNormals(normals), mVertexCount(vertexCount), mTriangles(triangles),
          mTriangleCount(triangleCount), mMaxRange(maxRange) {}
    std::size_t maxRange() const override { return mMaxRange; }
    std::size_t vertexCount() const override { return mVertexCount; }
    std::size_t triangleCount() const override { return mTriangleCount; }
    bool hasNormals() const override { return mNormals != nullptr; }
    Eigen::Vector3d origin() const override { return mOrigin; }
    const Eigen::Vector3f* vertices(std::size_t begin, std::size_t) const override { return mVertices + begin; }
    const Eigen::Vector3f* normals(std::size_t begin, std::size_t) const override { return mNormals + begin; }
    const std::array<std::uint32_t, 3>* triangles(std::size_t begin, std::size_t) const override {
        return mTriangles + begin;
    }

private:
    Eigen::Vector3d mOrigin;
    const Eigen::Vector3f* mVertices;
    const Eigen::Vector3f* mNormals;  ///< null: none
    std::size_t mVertexCount;
    const std::array<std::uint32_t, 3>* mTriangles;
    std::size_t mTriangleCount;
    std::size_t mMaxRange;
};

/// Runs `consumer(*mesh)` on a new std::thread (not a TBB worker: its waits for the disk, fsync,
/// block no worker of the level set; its own parallel loops share the TBB pool). The arrays
/// behind `mesh` must stay in place and unchanged until finished() is true, finish() or the
/// destructor, which wait for the call: declared after what owns them, it ends first when an
/// exception unwinds.
class MeshConsumerThread {
public:
    MeshConsumerThread(const MeshConsumer& consumer, std::unique_ptr<const MeshSource> mesh);
    /// Waits for the call (an error of the consumer is dropped: the one unwinding is reported).
    ~MeshConsumerThread();
    MeshConsumerThread(const MeshConsumerThread&) = delete;
    MeshConsumerThread& operator=(const MeshConsumerThread&) = delete;
    /// Whether the call has returned (the arrays are free), without waiting.
    bool finished() const { return mFinished.load(std::memory_order_acquire); }
    /// Waits for the call and rethrows its exception, if any.
    void finish();

private:
    std::unique_ptr<const MeshSource> mMesh;
    std::exception_ptr mError;
    std::atomic<bool> mFinished{false};
    std::thread mThread;  ///< last: started once the rest is built
};

}  // namespace aniso
