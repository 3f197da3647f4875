// Stage 4: the colour field phi = sum of splats, sampled at voxel centres of a sparse FloatGrid.
//
// Per-leaf gather: every splat is binned to the 8^3-voxel leaves its bounding box touches,
// the (leaf, splat) pairs are binned, and each leaf sums its constant splats, then its kernel
// splats, each in splat order. No locks, no per-voxel atomics, and the result does not depend on the thread count.
// Only leaves inside some splat's support exist: memory follows the fluid.
#pragma once

#include "core/Interruption.h"
#include "surface/FieldSplats.h"
#include "surface/SurfaceMemory.h"
#include "vdb/RowCode.h"

#include <openvdb/openvdb.h>

#include <limits>

namespace aniso {

struct RasteriseOptions {
    double voxelSize = 0;    ///< world units
    double maxVoxels = 2e9;  ///< refuse (MemoryLimitError) a field with more allocated voxels than this
    /// The memory guard (surface/SurfaceMemory.h): refuse (MemoryLimitError) a frame whose
    /// estimated peak exceeds this many bytes, checked before the binning (particles and leaf
    /// visits) and before the leaves are allocated (with the allocated voxels). +inf: off.
    double memoryLimitBytes = std::numeric_limits<double>::infinity();
    bool levelSet = false;  ///< the estimate includes the level set (a .vdb output)
    /// Deep-interior tiles (Wang's fill, skipped work): a leaf touched by constant splats only,
    /// whose field at its centre and its 8 corner voxels exceeds this value, becomes one active
    /// tile holding the centre value instead of 512 evaluated voxels. No voxel next to the
    /// surface is in such a leaf, so the mesh does not change (tested). +inf: off.
    double interiorTileAbove = std::numeric_limits<double>::infinity();
    /// Settled voxels (Wang's fill, skipped work): where a voxel and its 26 neighbours all hold a
    /// constant fill above this value (the iso value), the kernel splats skip the voxel's row
    /// of 8 (a leaf settled whole becomes a tile). Kernels only add to the field, so such voxels
    /// stay inside and no cell of the mesher with a sign change has them as a corner: the mesh
    /// is the same (tested), the field there a lower bound above iso. Skips 19 % of the kernel
    /// rows on the fluid_cube frame 8, 6 % on the thin hilbert frame (its interior is small).
    /// Costs one look at the leaf's own values per leaf with kernels, and the 26 neighbours'
    /// where rows may be settled. +inf: off.
    double skipSettledAbove = std::numeric_limits<double>::infinity();
    /// The instruction set of the rows of 8 voxels (vdb/RowCode.h: AVX2 where the processor has
    /// it, else SSE2 where the target has it, else scalar): the same arithmetic, the same bits
    /// (tested); RowCode::Scalar picks the scalar rows.
    RowCode simdRows = RowCode::Fastest;
    /// Asked per few leaves in the passes over the leaves (optional): throws Interrupted, the
    /// leaves made so far freed.
    const InterruptQuery* interrupt = nullptr;
};

/// The options of the pipeline's rasteriser for `settings` (voxel, guards, Wang's interior tiles
/// and settled rows as settings.wang switches them).
RasteriseOptions rasteriseOptions(const ResolvedSettings& settings);

/// Rasterises the splats into a fog volume named "density" (background 0, active where phi > 0).
/// With `size`, the counts of the memory estimate are stored there (leaf visits, allocated voxels).
openvdb::FloatGrid::Ptr rasteriseField(const FieldSplats& splats, const RasteriseOptions& options,
                                       SurfaceSize* size = nullptr);

}  // namespace aniso
