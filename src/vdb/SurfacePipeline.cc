#include "vdb/SurfacePipeline.h"

#include "core/Errors.h"
#include "core/FreedMemory.h"

#include "surface/EdgeSharpening.h"
#include "surface/FieldSplats.h"
#include "surface/MeshSmoothing.h"
#include "vdb/MeshConsumerThread.h"
#include "vdb/MeshField.h"
#include "vdb/MeshLevelSet.h"
#include "vdb/RasteriseField.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/VelocityField.h"
#include "vdb/ZhuBridson.h"

#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace aniso {

namespace {
void initialiseOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

/// The consumer reads the mesh in ranges of this many elements: the OBJ writer's line buffer (one
/// block of 32,768 lines, 2.6 MB) is then not on top of the level set's memory (its whole-mesh
/// batches, up to 42 MB, raised the peak of violent_splash by 19 MiB).
constexpr std::size_t kConsumerRange = std::size_t(1) << 15;

/// A mesh in a grid's index space (relative to `origin`) read as the world-space mesh
/// indexMeshToWorld makes of it, a range at a time: the same float vertices, without a world
/// copy of the whole array while the level set reads the index-space one. The arrays are not
/// owned: read through pointers, they stay in place (the vertices too when the mesh gets its
/// world ones: MeshBeside::indexVertices).
class IndexMeshAsWorld : public MeshSource {
public:
    IndexMeshAsWorld(const TriangleMesh& indexMesh, const openvdb::math::Transform& transform, const openvdb::Coord& origin)
        : mTransform(transform), mOrigin(origin), mCount(indexMesh.vertices.size()),
          mNormals(indexMesh.normals.data()), mTriangles(indexMesh.triangles.data()),
          mTriangleCount(indexMesh.triangles.size()), mHasNormals(!indexMesh.normals.empty()),
          mIndexVertices(indexMesh.vertices.data()),
          mShift(meshWorldShift(mIndexVertices, mCount, transform, origin)) {}  // as indexMeshToWorld
    std::size_t maxRange() const override { return kConsumerRange; }
    std::size_t vertexCount() const override { return mCount; }
    std::size_t triangleCount() const override { return mTriangleCount; }
    bool hasNormals() const override { return mHasNormals; }
    Eigen::Vector3d origin() const override { return mShift; }
    const Eigen::Vector3f* vertices(std::size_t begin, std::size_t end) const override {
        mWorld.assign(mIndexVertices + begin, mIndexVertices + end);
        indexVerticesToWorld(mWorld.data(), mWorld.size(), mTransform, mOrigin, mShift);
        return mWorld.data();
    }
    const Eigen::Vector3f* normals(std::size_t begin, std::size_t) const override { return mNormals + begin; }
    const std::array<std::uint32_t, 3>* triangles(std::size_t begin, std::size_t) const override {
        return mTriangles + begin;
    }

private:
    const openvdb::math::Transform mTransform;  ///< a copy: the field may go before the consumer ends
    openvdb::Coord mOrigin;
    std::size_t mCount;
    const Eigen::Vector3f* mNormals;
    const std::array<std::uint32_t, 3>* mTriangles;
    std::size_t mTriangleCount;
    bool mHasNormals;
    const Eigen::Vector3f* mIndexVertices;
    Eigen::Vector3d mShift;
    mutable std::vector<Eigen::Vector3f> mWorld;  ///< the last range in world units
};

/// The finished mesh's consumer (MeshConsumerThread.h), while the level set and the velocities
/// are built: the index-space vertices it may still read once the mesh has its world ones, and
/// the thread, declared last so that it is waited for before the arrays it reads go. Declared
/// after the result.
struct MeshBeside {
    std::vector<Eigen::Vector3f> indexVertices;  ///< kept for the consumer when it outlasts the level set
    std::optional<MeshConsumerThread> thread;
    /// Waits for the consumer (rethrowing its error), then frees what only it needed.
    void finish() {
        if (thread) thread->finish();
        indexVertices = std::vector<Eigen::Vector3f>();
    }
};

/// Meshes `field` in its index space, smooths the mesh, builds the level set of the smoothed mesh
/// (with s.buildLevelSet; signs far from it from `field`), and moves the mesh to world units.
/// `field` is released after the meshing unless the level set needs it (the caller holds another
/// reference when it keeps the field). With `meshReady`, the mesh goes to it in world units on a
/// thread of `beside` as soon as it is smoothed, before the level set (read a range at a time
/// from the index-space vertices the level set reads too: a world copy, 12 B a vertex, is made
/// after the level set only if the consumer is still reading them then).
void meshSmoothAndLevelSet(openvdb::FloatGrid::Ptr field, const openvdb::Coord& origin, double isoValue,
                           const ResolvedSettings& s, SurfaceResult& result, StageTimer& timer,
                           const InterruptQuery* interrupt, const MeshConsumer& meshReady, MeshBeside& beside) {
    const openvdb::math::Transform::Ptr transform = field->transformPtr();
    {
        auto t = timer.scope("mesh");
        result.mesh = meshIsoSurfaceInIndexSpace(*field, isoValue, s.adaptivity, origin);
    }
    if (!s.buildLevelSet) field.reset();
    returnFreedMemory();  // the mesher's freed pages (and the field's): not on top of the smoothing's
    throwIfInterrupted(interrupt, "mesh");
    smoothMesh(result.mesh, s.meshSmoothing, timer, interrupt);  // and the normals
    sharpenEdges(result.mesh, s.edgeSharpening, timer);
    throwIfInterrupted(interrupt, "smooth mesh");
    if (meshReady && !s.buildLevelSet) {  // nothing reads the index-space mesh: to world units first
        {
            auto t = timer.scope("mesh");
            indexMeshToWorld(result.mesh, *transform, origin);
        }
        const TriangleMesh& m = result.mesh;
        beside.thread.emplace(meshReady, std::make_unique<MeshArraysSource>(
                                             m.origin, m.vertices.data(), m.normals.empty() ? nullptr : m.normals.data(),
                                             m.vertices.size(), m.triangles.data(), m.triangles.size(), kConsumerRange));
        return;
    }
    if (meshReady) beside.thread.emplace(meshReady, std::make_unique<IndexMeshAsWorld>(result.mesh, *transform, origin));
    if (s.buildLevelSet) {
        auto t = timer.scope("level set");
        result.grids->surface =
            meshToSurfaceLevelSet(result.mesh, origin, *field, isoValue, s.halfWidthVoxels, interrupt);
    }
    throwIfInterrupted(interrupt, "level set");
    auto t = timer.scope("mesh");
    if (beside.thread && !beside.thread->finished()) {
        // The consumer still reads the index-space vertices: the world ones in a new array.
        TriangleMesh world;
        world.vertices = result.mesh.vertices;
        indexMeshToWorld(world, *transform, origin);
        beside.indexVertices.swap(result.mesh.vertices);  // the same buffer, kept in place
        result.mesh.vertices = std::move(world.vertices);
        result.mesh.origin = world.origin;
        return;
    }
    indexMeshToWorld(result.mesh, *transform, origin);
}

/// Motion blur: `v` on the level set's band and on the mesh vertices, when the frame has velocities.
void addVelocities(const ParticleFrame& frame, const ResolvedSettings& s, SurfaceResult& result, StageTimer& timer) {
    if (!s.buildVelocities || frame.velocity.size() != frame.size() || frame.empty()) return;
    auto t = timer.scope("velocity");
    VelocitySampling sampling;
    sampling.kernelRadius = s.kernelRadius;
    sampling.voxelSize = s.voxelSize;
    SurfaceVelocity v = interpolateVelocities(frame, sampling, result.grids->surface.get(), result.mesh.vertices,
                                              result.mesh.origin);
    result.grids->velocity = std::move(v.band);
    result.mesh.velocities = std::move(v.vertices);
}

/// Every length of `s` divided by `k` (the volume by k^3): the same method in other units.
ResolvedSettings scaledSettings(ResolvedSettings s, double k) {
    s.particleRadius /= k;
    s.particleVolume /= k * k * k;
    s.voxelSize /= k;
    s.kernelRadius /= k;
    s.neighbourRadius /= k;
    return s;
}

}  // namespace

SurfaceResult reconstructSurface(const ParticleFrame& frame, const ResolvedSettings& s, StageTimer& timer,
                                 const InterruptQuery* interrupt, const MeshConsumer& meshReady) {
    if (s.voxelSize * s.voxelSize * s.voxelSize < kMinVoxelVolume) {
        // Below OpenVDB's smallest voxel: mesh in units of the particle radius and scale back.
        if (s.buildLevelSet)
            throw UsageError("voxel size " + std::to_string(s.voxelSize) +
                             " world units is below the smallest voxel OpenVDB accepts (1.44e-5: voxel^3 must be "
                             ">= 3e-15), so no .vdb can hold it: write --obj/--ply only, use a larger --voxel-size, "
                             "or give the scene in smaller units (millimetres instead of metres)");
        const double k = s.particleRadius;
        ParticleFrame unit = frame;
        for (auto& p : unit.position) p /= k;
        for (auto& v : unit.velocity) v /= float(k);
        if (!unit.mass.empty()) for (auto& m : unit.mass) m = float(double(m) / (k * k * k));
        SurfaceResult result = reconstructSurface(unit, scaledSettings(s, k), timer, interrupt);
        result.mesh.origin *= k;
        for (auto& v : result.mesh.vertices) v = (v.cast<double>() * k).cast<float>();
        for (auto& v : result.mesh.velocities) v *= float(k);
        result.grids = std::make_shared<SurfaceGrids>();  // grids in radius units: not for output
        return result;
    }
    initialiseOpenVdb();
    SurfaceResult result;
    MeshBeside beside;  // after the result: its thread is waited for before the mesh goes
    result.particles = frame.size();
    result.grids = std::make_shared<SurfaceGrids>();
    // The memory guard, before stage 1 (the particles alone), then in the rasteriser.
    SurfaceSize size;
    size.particles = frame.size();
    size.levelSet = s.buildLevelSet;
    checkSurfaceMemory(size, s.memoryLimitBytes);
    result.size = size;
    result.estimatedBytes = estimateSurfaceBytes(size);

    if (s.method == SurfaceMethod::ZhuBridson) {
        {
            auto t = timer.scope("rasterise");
            ZhuBridsonOptions o;
            o.voxelSize = s.voxelSize;
            o.sphereRadius = s.particleRadius;
            o.searchRadius = s.kernelRadius;
            o.halfWidthVoxels = s.halfWidthVoxels;
            result.grids->surface = zhuBridsonLevelSet(frame, o);
        }
        throwIfInterrupted(interrupt, "rasterise");
        result.nearSurfaceParticles = frame.size();
        result.activeVoxels = result.grids->surface->activeVoxelCount();
        result.leafNodes = result.grids->surface->tree().leafCount();
        const openvdb::FloatGrid::Ptr unsmoothed = result.grids->surface;
        meshSmoothAndLevelSet(unsmoothed, indexMeshOrigin(*unsmoothed), 0.0, s, result, timer, interrupt, meshReady,
                              beside);
        addVelocities(frame, s, result, timer);
        throwIfInterrupted(interrupt, "velocity");
        beside.finish();
        result.meshConsumed = beside.thread.has_value();
        return result;
    }

    {
        // The splats (kernels, centres, fill) are freed once the field is rasterised: the mesh,
        // the smoothing and the level set do not need them, and the meshing is the frame's peak.
        const FieldSplats splats = buildFieldSplats(frame, s, timer, nullptr, interrupt);
        throwIfInterrupted(interrupt, "kernels");
        result.nearSurfaceParticles = splats.nearSurface;
        auto t = timer.scope("rasterise");
        RasteriseOptions o = rasteriseOptions(s);
        o.interrupt = interrupt;
        result.grids->density = rasteriseField(splats, o, &size);
    }
    result.size = size;
    result.estimatedBytes = estimateSurfaceBytes(size);
    result.activeVoxels = result.grids->density->activeVoxelCount();
    result.leafNodes = result.grids->density->tree().leafCount();
    throwIfInterrupted(interrupt, "rasterise");
    // A mesh-only run needs no field after the meshing: it is freed before the smoothing.
    openvdb::FloatGrid::Ptr field =
        s.keepColourField || s.buildLevelSet ? result.grids->density : std::move(result.grids->density);
    // The particles' origin (not the field's): a tile knows it (vdb/TiledSurface.h, TilePartial.h).
    meshSmoothAndLevelSet(std::move(field), particleMeshOrigin(frame.position, s.voxelSize), s.isoValue, s, result,
                          timer, interrupt, meshReady, beside);
    addVelocities(frame, s, result, timer);
    throwIfInterrupted(interrupt, "velocity");
    beside.finish();
    result.meshConsumed = beside.thread.has_value();
    return result;
}

}  // namespace aniso
