#include "vdb/SurfacePipeline.h"

#include "surface/FieldSplats.h"
#include "vdb/MeshField.h"
#include "vdb/RasteriseField.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/VelocityField.h"
#include "vdb/ZhuBridson.h"

#include <mutex>

namespace aniso {

namespace {
void initialiseOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}
/// Motion blur: `v` on the level set's band and on the mesh vertices, when the frame has velocities.
void addVelocities(const ParticleFrame& frame, const ResolvedSettings& s, SurfaceResult& result, StageTimer& timer) {
    if (frame.velocity.size() != frame.size() || frame.empty()) return;
    auto t = timer.scope("velocity");
    if (result.grids->surface) result.grids->velocity = velocityOnBand(frame, *result.grids->surface, s.kernelRadius);
    velocityOnMesh(frame, result.mesh, s.kernelRadius);
}

}  // namespace

SurfaceResult reconstructSurface(const ParticleFrame& frame, const ResolvedSettings& s, StageTimer& timer) {
    initialiseOpenVdb();
    SurfaceResult result;
    result.particles = frame.size();
    result.grids = std::make_shared<SurfaceGrids>();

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
        auto t = timer.scope("mesh");
        result.mesh = meshIsoSurface(*result.grids->surface, 0.0, s.adaptivity);
        result.nearSurfaceParticles = frame.size();
        result.activeVoxels = result.grids->surface->activeVoxelCount();
        result.leafNodes = result.grids->surface->tree().leafCount();
        addVelocities(frame, s, result, timer);
        return result;
    }

    const FieldSplats splats = buildFieldSplats(frame, s, timer);
    result.nearSurfaceParticles = splats.nearSurface;
    {
        auto t = timer.scope("rasterise");
        RasteriseOptions o;
        o.voxelSize = s.voxelSize;
        o.maxVoxels = s.maxVoxels;
        // Wang: leaves deep inside (constant fill only, field well above iso) become tiles.
        if (s.method == SurfaceMethod::Wang && s.wang.interiorTiles) o.interiorTileAbove = 1.5 * s.isoValue;
        result.grids->density = rasteriseField(splats, o);
    }
    result.activeVoxels = result.grids->density->activeVoxelCount();
    result.leafNodes = result.grids->density->tree().leafCount();
    {
        auto t = timer.scope("mesh");
        result.mesh = meshIsoSurface(*result.grids->density, s.isoValue, s.adaptivity);
    }
    if (s.buildLevelSet) {
        auto t = timer.scope("level set");
        result.grids->surface = fogToSurfaceLevelSet(*result.grids->density, s.isoValue, s.halfWidthVoxels);
    }
    addVelocities(frame, s, result, timer);
    return result;
}

}  // namespace aniso
