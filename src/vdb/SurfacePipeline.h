// The surfacing pipeline, from a particle frame to a level set and a mesh.
// This header is free of OpenVDB: the grids stay behind an opaque handle.
//
// Stages (each timed under its name in the StageTimer):
//   1. "neighbours"      uniform-grid neighbour search              (core/NeighbourGrid)
//   2. "statistics"      weighted mean, covariance, eigen-analysis  (surface/NeighbourhoodStats)
//   3. "kernels"         kernel matrices G or G'                    (surface/AnisotropicKernel)
//   4. "classification"  near-surface / interior                    (surface/Classification)
//   5. "rasterise"       colour field into a sparse FloatGrid       (vdb/RasteriseField)
//   6. "mesh"            volumeToMesh at the iso value, in index    (vdb/MeshField)
//                        space (moved to world units after 8)
//   7. "smooth mesh"     non-shrinking low-pass of the mesh         (surface/MeshSmoothing)
//                        (every method; the colour field is not smoothed)
//   8. "level set"       narrow-band signed distance to the         (vdb/MeshLevelSet)
//                        smoothed mesh: its zero is the .obj/.ply
//   9. "velocity"        v on the band and the mesh (motion blur)   (vdb/VelocityField)
//                        (after the smoothing: sampled at the smoothed vertices)
#pragma once

#include "core/Interruption.h"
#include "core/ParticleFrame.h"
#include "core/StageTimer.h"
#include "surface/Mesh.h"
#include "surface/SurfaceMemory.h"
#include "surface/SurfaceSettings.h"
#include "vdb/MeshConsumer.h"
#include "vdb/VdbWriter.h"

#include <cstddef>
#include <memory>
#include <string>

namespace aniso {

struct SurfaceGrids;  // OpenVDB grids (vdb/SurfaceGrids.h), opaque here

struct SurfaceResult {
    TriangleMesh mesh;
    std::shared_ptr<SurfaceGrids> grids;
    std::size_t particles = 0;
    std::size_t nearSurfaceParticles = 0;  ///< all particles for isotropic / yu-turk / zhu-bridson
    std::size_t activeVoxels = 0;          ///< of the colour field (the level set for zhu-bridson)
    std::size_t leafNodes = 0;
    /// The counts the memory guard saw (particles only for zhu-bridson) and the memory model's
    /// estimate of the frame's peak from them, bytes (surface/SurfaceMemory.h).
    SurfaceSize size;
    double estimatedBytes = 0;
    /// The mesh was given to the reconstruction's `meshReady` (which returned) before the level set.
    bool meshConsumed = false;
};

/// Runs every stage on `frame` with `settings` (the level set only with settings.buildLevelSet).
/// An empty frame gives an empty result.
/// Throws MemoryLimitError, before the big allocations, when the estimated peak memory exceeds
/// settings.memoryLimitBytes or the allocated voxels settings.maxVoxels; UsageError when the frame
/// exceeds the 32-bit index range of VDB at this voxel size; Interrupted when `interrupt`
/// (optional: asked between the stages and inside the rasteriser, level set and smoothing) says
/// stop. Arrays of any float type, callbacks, OpenVDB interrupters: vdb/ReconstructSurface.h.
/// `meshReady` (optional): called on a thread of its own with the final mesh in world units
/// (without velocities) as soon as it is smoothed, while the level set and the velocities are
/// built; waited for before returning (its error thrown then) or throwing (its error dropped);
/// result.meshConsumed says it was called. Not for a frame below OpenVDB's smallest voxel
/// (meshed in radius units and scaled back).
SurfaceResult reconstructSurface(const ParticleFrame& frame, const ResolvedSettings& settings, StageTimer& timer,
                                 const InterruptQuery* interrupt = nullptr, const MeshConsumer& meshReady = {});


}  // namespace aniso
