// A frame surfaced tile by tile: the same grids and mesh as reconstructSurface
// (vdb/SurfacePipeline.h), with a fraction of its particles and voxels live at a time.
//
// The tiles are axis-aligned boxes of whole 8^3 leaves on the voxel lattice (N x M x K of them,
// the outermost ones open towards infinity), so a leaf never straddles two tiles. A tile runs
//   A. stages 1-5 (neighbours .. rasterise) on the particles within its box plus a halo of
//      lambda l (splat centre) + h t_max (kernel support) + max(l, h) (the statistics of those
//      particles) + 2 voxels (the rasteriser's settled-row test reads one voxel around), in the
//      frame's order and on the frame's neighbour lattice (surface/FieldSplats.h): every sum over
//      neighbours and every per-leaf sum over splats runs over the same terms in the same
//      order as untiled, so the colour field's leaves of the box are bit-identical;
//   B. the mesh, its smoothing and the level set on the (merged) colour field of its box plus a
//      margin of meshMarginVoxels (tileHalo): the smoothing is global, but each of its passes
//      reads one ring (one cell), so a vertex within meshMarginVoxels - (rings + level set
//      reach) of the box sees the untiled mesh around it, in the untiled triangle order
//      (volumeToMesh emits polygons leaf by leaf in coordinate order). The tile keeps the
//      triangles whose centroid's cell lies in its box, the level set's leaves in its box, and
//      welds vertices at the faces by their unsmoothed position (the bits volumeToMesh computed
//      from the voxel values of the edge, the same in every tile: their voxel-edge identity);
//   C. the velocities of its band leaves and its vertices (those it added in B) from the
//      particles within h + 2 sqrt(3) s voxels + 4 voxels of its box (vdb/VelocityField.h: sums in a fixed order).
// The mesh is in index space relative to the frame's origin (particleMeshOrigin, vdb/MeshField.h:
// from the particles, so a lone tile task knows it too, vdb/TilePartial.h), as reconstructSurface
// meshes, so every float is the one reconstructSurface computes. Tested (tests/vdb/test_TiledSurface.cc):
// the grids' topology and buffers byte for byte, the mesh's vertices and triangles equal as sets.
#pragma once

#include "core/ParticleFrame.h"
#include "core/StageTimer.h"
#include "core/TileParticleSource.h"
#include "surface/SurfaceSettings.h"
#include "vdb/SurfacePipeline.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace aniso {

class MeshSpill;

/// The most tiles per axis reconstructSurfaceWithinMemory tries (8^3 = 512 tiles).
inline constexpr int kMaxTilesPerAxis = 8;

/// Tiles along x, y, z (each >= 1).
struct TileCounts {
    std::array<int, 3> n{1, 1, 1};
    int total() const { return n[0] * n[1] * n[2]; }
};

/// The widths a tile reads beyond its box.
struct TileHalo {
    double fieldWorld = 0;     ///< particles for stages 1-5, world units
    double velocityWorld = 0;  ///< particles for the velocities, world units
    int meshMarginVoxels = 0;  ///< colour field around the box for the mesh and the level set, voxels (a multiple of 8)
    int smoothingRings = 0;    ///< rings the smoothing reads (passes, normals and weights)
};

/// The halo of `settings` (see the file comment).
TileHalo tileHalo(const ResolvedSettings& settings);

/// What one tile did.
struct TileReport {
    int index = 0;                              ///< 0 .. tiles - 1, x fastest
    std::array<std::int64_t, 6> box{};          ///< voxel range [x0, x1) [y0, y1) [z0, z1) (outermost open: +-2^31)
    std::size_t fieldParticles = 0;             ///< particles of stage A (box + halo)
    std::size_t ownParticles = 0;               ///< of those, the particles whose voxel lies in the box
    std::size_t velocityParticles = 0;          ///< particles of stage C
    std::size_t readParticles = 0;              ///< particles read from the file for stages A and C (0: from memory)
    std::size_t fieldLeaves = 0;                ///< leaves rasterised (box + halo)
    std::size_t ownLeaves = 0;                  ///< of those, in the box
    double estimatedBytes = 0;                  ///< memory model of stage A (surface/SurfaceMemory.h)
    double seconds = 0;                         ///< wall clock, stages A-C
    double rssMiB = 0;                          ///< resident set after stage A of the tile
    double peakMiB = 0;                         ///< the largest resident set during stages A-C of the tile (core/ResidentPeak.h)
};

/// reconstructSurface(frame, settings, timer) computed tile by tile (see the file comment):
/// the same grids and mesh. The memory guard (settings.memoryLimitBytes) applies per tile.
/// With `reports`, one TileReport per tile; `interrupt` (optional) is asked between the tiles
/// and inside their stages (throws Interrupted). Throws UsageError for zhu-bridson (one level set
/// per particle sphere, not tiled) and for voxels below OpenVDB's smallest, and what
/// reconstructSurface throws.
/// With `spill` (io/MeshSpill.h), the merged mesh goes to it tile by tile (OutputError when it
/// cannot) and is not held: the result's mesh has no vertices, only its origin (the spill's,
/// finished), and no vertex velocities are computed (the grids are the same).
/// Under a finite limit the guard counts the whole process (vdb/TileChoice.h): stage A's tiles
/// `residentBytes` (what the process holds as the tiles start: the program, its libraries, the
/// frame) plus the merged colour field; after stage A, the mesh phase from the resident set then
/// (`residentBytes` plus the merged field) and the merged field's leaves (MeshPhaseOverMemory,
/// naming a tiling that fits). `residentBytes` NaN: measured, as the tiles start and after stage A.
SurfaceResult reconstructSurfaceTiled(const ParticleFrame& frame, const ResolvedSettings& settings,
                                      const TileCounts& tiles, StageTimer& timer,
                                      std::vector<TileReport>* reports = nullptr,
                                      const InterruptQuery* interrupt = nullptr, MeshSpill* spill = nullptr,
                                      double residentBytes = std::numeric_limits<double>::quiet_NaN());

/// The same from `particles` (core/TileParticleSource.h): a source that reads a file (an H5Part
/// cache, cache/H5PartTileReader.h) gives each tile its particles from the file, so the frame's
/// arrays are never held whole (the frame done whole, counts 1 x 1 x 1, reads them all).
SurfaceResult reconstructSurfaceTiled(const TileParticleSource& particles, const ResolvedSettings& settings,
                                      const TileCounts& tiles, StageTimer& timer,
                                      std::vector<TileReport>* reports = nullptr,
                                      const InterruptQuery* interrupt = nullptr, MeshSpill* spill = nullptr,
                                      double residentBytes = std::numeric_limits<double>::quiet_NaN());

/// The frame whole (reconstructSurface) or tile by tile, k x k x k tiles for k = 2 ..
/// maxTilesPerAxis: the first k that the estimate before stage 1 (vdb/TileChoice.h) finds within
/// settings.memoryLimitBytes, so a frame too big whole never runs its statistics whole; then, when
/// a stage's guard still refuses (MemoryLimitError: its later counts exceed the limit, with the
/// frame's particles and the merged colour field resident), the next k; when the mesh phase does
/// not fit (MeshPhaseOverMemory, after stage A), the k it names. `reports` is left empty
/// for a frame done whole. Throws MemoryLimitError when no tiling fits, and for zhu-bridson (not
/// tiled) the whole frame's. `spill` and `residentBytes` as reconstructSurfaceTiled's (the tile
/// choice before stage 1 counts `residentBytes` too), `spill` used (finished) only when the
/// frame is tiled; `meshReady` (reconstructSurface's) only when it is done whole.
SurfaceResult reconstructSurfaceWithinMemory(const ParticleFrame& frame, const ResolvedSettings& settings,
                                             StageTimer& timer, std::vector<TileReport>& reports,
                                             int maxTilesPerAxis = kMaxTilesPerAxis, const InterruptQuery* interrupt = nullptr,
                                             MeshSpill* spill = nullptr,
                                             double residentBytes = std::numeric_limits<double>::quiet_NaN(),
                                             const MeshConsumer& meshReady = {});

/// The same from `particles`: a frame done whole reads all of them first.
SurfaceResult reconstructSurfaceWithinMemory(const TileParticleSource& particles, const ResolvedSettings& settings,
                                             StageTimer& timer, std::vector<TileReport>& reports,
                                             int maxTilesPerAxis = kMaxTilesPerAxis, const InterruptQuery* interrupt = nullptr,
                                             MeshSpill* spill = nullptr,
                                             double residentBytes = std::numeric_limits<double>::quiet_NaN(),
                                             const MeshConsumer& meshReady = {});

/// Whether a frame of `particles` particles may exceed settings.memoryLimitBytes done whole: the
/// model's bound with every splat at its most leaves (false: it fits whole, whatever its
/// positions; chooseTilesBeforeStatistics then skips its pass). Reads no position.
bool mayExceedMemoryWhole(std::size_t particles, const ResolvedSettings& settings);

}  // namespace aniso
