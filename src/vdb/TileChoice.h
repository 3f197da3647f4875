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
#pragma once

#include "core/ParticleFrame.h"
#include "surface/SurfaceMemory.h"
#include "surface/SurfaceSettings.h"
#include "vdb/TiledSurface.h"

#include <vector>

namespace aniso {

/// The counts of the memory model for each tile of `counts` (x fastest, as TileReport::index),
/// before stage 1: particles within the field halo of the tile's box and their (leaf, splat)
/// pairs as half-width-h boxes; allocated and kernel voxels 0. levelSet from settings.buildLevelSet.
std::vector<SurfaceSize> tileSizesBeforeStatistics(const ParticleFrame& frame, const ResolvedSettings& settings,
                                                   const TileCounts& counts);

/// What the choice found: k tiles per axis (1: the frame whole) and the estimate it judged,
/// bytes (the frame's, or its largest tile's plus the frame's arrays).
struct TileChoice {
    int perAxis = 1;
    double estimatedBytes = 0;
};

/// The smallest k in 1 .. maxTilesPerAxis whose every tile's estimate (k = 1: the frame's; k > 1:
/// a tile's plus the frame's arrays, which stay resident) is within settings.memoryLimitBytes.
/// Throws MemoryLimitError naming the largest tile's estimate at maxTilesPerAxis and the limit
/// when none is.
TileChoice chooseTilesBeforeStatistics(const ParticleFrame& frame, const ResolvedSettings& settings,
                                       int maxTilesPerAxis);

}  // namespace aniso
