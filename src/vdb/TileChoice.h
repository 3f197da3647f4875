// How many tiles a frame needs under a memory limit, decided before stage 1 (the neighbours and
// the statistics, which hold ~240 B a particle: the peak of a compact frame), from what the
// positions alone tell: each tile's particles (box + field halo, vdb/TiledSurface.h) and its
// rasteriser pairs, every particle counted as the box of half width h (kernel radius) that the
// rasteriser gives an interior splat (vdb/LeafBins.h: the leaves the box touches). The memory
// model (surface/SurfaceMemory.h) turns those counts into bytes; a tile also keeps the frame's
// arrays resident. Cost: one pass over the positions per tiling tried, in parallel.
//
// A lower bound where kernel voxels dominate (sprays: the surface's leaves are known only after
// the binning), so the guards of the stages still apply (reconstructSurfaceWithinMemory then
// tries the next tiling).
//
// The budget counts the whole process, not a tile alone. What stays resident while the tiles run
// is measured, not modelled: the resident set as the tiles start (the program, its libraries and
// the frame's particles, or none of them for a frame read tile by tile from an H5Part cache,
// cache/H5PartTileReader.h, whose tiles then count their read buffers: residentBytesNow) for
// stage A, and again after stage A (plus the merged colour field) for stage B, whose need is then
// known from the merged field's leaves (meshPhaseChoice): each tile's mesh work on the leaves
// within its box plus the mesh margin, the merged level set and `v` (bounded by the colour field's
// bytes: their band leaves lie among its leaves), and the .vdb write's buffers.
#pragma once

#include "core/ParticleFrame.h"
#include "surface/SurfaceMemory.h"
#include "surface/SurfaceSettings.h"
#include "core/Errors.h"
#include "vdb/TiledSurface.h"

#include <openvdb/openvdb.h>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace aniso {

/// What the model says the process holds with `frame` loaded, bytes: its base plus the frame's
/// arrays (surface/SurfaceMemory.h, vdb/TileStages.h). The stand-in wherever no resident set is
/// measured (NaN residentBytes below, and residentBytesNow where the system does not say).
double modelResidentBytes(const ParticleFrame& frame);
double modelResidentBytes(const TileParticleSource& particles);  ///< its base plus what `particles` holds

/// The resident set of the process now, bytes (core/ResourceUsage.h); where the system does not
/// say, modelResidentBytes(frame).
double residentBytesNow(const ParticleFrame& frame);
double residentBytesNow(const TileParticleSource& particles);

/// The bytes a tile's stage A adds to what is resident: the model of surface/SurfaceMemory.h
/// without its base (the process's bytes before a frame, measured instead).
double tileFieldWorkBytes(const SurfaceSize& size);

/// The .vdb writer's buffers (vdb/VdbWriter.h, vdb/ParallelBuffersGrid.h: 16 blocks of 512
/// leaves serialised at a time, <= 16 MiB, and the file's 1 MiB stream buffer), bytes.
inline constexpr double kVdbWriteBufferBytes = 17.0 * 1048576.0;

/// The counts of the memory model for each tile of `counts` (x fastest, as TileReport::index),
/// before stage 1: particles within the field halo of the tile's box and their (leaf, splat)
/// pairs as half-width-h boxes; allocated and kernel voxels 0. levelSet from settings.buildLevelSet.
std::vector<SurfaceSize> tileSizesBeforeStatistics(const ParticleFrame& frame, const ResolvedSettings& settings,
                                                   const TileCounts& counts);
/// The same over the runs of `particles`' positions (one pass; the counts are sums of whole
/// numbers, the same in any order and for any runs).
std::vector<SurfaceSize> tileSizesBeforeStatistics(const TileParticleSource& particles, const ResolvedSettings& settings,
                                                   const TileCounts& counts);

/// What the choice found: k tiles per axis (1: the frame whole) and the estimate it judged,
/// bytes (the frame's, or its largest tile's plus the frame's arrays).
struct TileChoice {
    int perAxis = 1;
    double estimatedBytes = 0;
};

/// The smallest k in 1 .. maxTilesPerAxis whose every tile's estimate (k = 1: the frame's; k > 1:
/// `residentBytes`, what the process holds as the tiles start, plus a tile's field work or, with
/// the level set, the .vdb write's buffers where larger: a floor of the mesh phase) is
/// within settings.memoryLimitBytes. `residentBytes` NaN: the model's base plus the frame's arrays.
/// Throws MemoryLimitError naming the largest tile's estimate at maxTilesPerAxis and the limit
/// when none is.
TileChoice chooseTilesBeforeStatistics(const ParticleFrame& frame, const ResolvedSettings& settings,
                                       int maxTilesPerAxis, double residentBytes = std::numeric_limits<double>::quiet_NaN());
/// The same for `particles`; k > 1 also counts its read buffers (particlesNear's) beside a tile's work.
TileChoice chooseTilesBeforeStatistics(const TileParticleSource& particles, const ResolvedSettings& settings,
                                       int maxTilesPerAxis, double residentBytes = std::numeric_limits<double>::quiet_NaN());

/// The mesh phase (stage B, then the write) of a tiling over the memory limit: `tilesPerAxis` is
/// the smallest k whose k^3 tiles' mesh phase fits (0: none up to the largest tried), which
/// reconstructSurfaceWithinMemory runs instead (the colour field, the same for every tiling, is
/// then rebuilt: stage A of the new tiling).
struct MeshPhaseOverMemory : MemoryLimitError {
    MeshPhaseOverMemory(const std::string& what, int tilesPerAxis) : MemoryLimitError(what), tilesPerAxis(tilesPerAxis) {}
    int tilesPerAxis = 0;
};

// The mesh phase's model, fitted to the peaks of tiled `--vdb --obj` and `--obj` runs over the
// resident set after stage A (bench/scaling.md, session 11: blocks of 64,000, 216,000 and 1e6
// particles, 2^3-4^3 tiles; 0 to 6 MiB above the measured rise): per voxel of the colour field's
// leaves within the largest tile's box plus mesh margin (its copied field, volumeToMesh, the
// mesh, the smoothing, its level set), per byte of the merged colour field (what the tiles leave
// resident: the merged level set, the weld index, the spill's buffers), and with the level set
// the .vdb write's buffers.
inline constexpr double kMeshPhaseBytesPerVoxel = 20.0;
inline constexpr double kMergedPerColourField = 1.0;
inline constexpr double kMergedPerColourFieldVelocity = 3.0;  ///< `v`: Vec3f on the band's leaves (not fitted)

/// What the mesh phase of tiles `counts` needs at most, bytes: `residentBytes` (the process after
/// stage A, the merged colour field `density` in it) plus the model above: for its largest tile,
/// the mesh work of the colour field's leaves within its box plus halo.meshMarginVoxels, the
/// merged grids and, with the level set, the .vdb write's buffers.
double meshPhaseBytes(const TileParticleSource& particles, const openvdb::FloatGrid& density, const ResolvedSettings& settings,
                      const TileCounts& counts, double residentBytes);

/// Throws MeshPhaseOverMemory when meshPhaseBytes(counts) exceeds settings.memoryLimitBytes,
/// naming the smallest k x k x k tiling (k up to maxTilesPerAxis) whose mesh phase fits.
void requireMeshPhaseWithinMemory(const TileParticleSource& particles, const openvdb::FloatGrid& density,
                                  const ResolvedSettings& settings, const TileCounts& counts, double residentBytes,
                                  int maxTilesPerAxis);

}  // namespace aniso
