// Splat rows, the inner loop of the rasteriser (vdb/RasteriseField.h): one splat added to one
// 8^3-voxel leaf buffer, rows of 8 voxels along z at a time (scalar, SSE2 or AVX2: the same bits;
// the row arithmetic is in vdb/SplatRowKernels.h).
#pragma once

#include "vdb/KernelSetup.h"
#include "vdb/LeafBins.h"
#include "vdb/RowCode.h"

#include <cstdint>

namespace aniso::raster {

/// Adds splat `s` (its voxel-index box `box`) to the leaf buffer `buf` of the leaf at `origin`
/// (offset = 64 x + 8 y + z, the LeafNode layout; `voxel` in world units): a kernel splat
/// amplitude P(|G (x - centre)|) at each voxel centre x with |G (x - centre)| < 1, a constant
/// splat its amplitude inside the sphere of radius halfExtent. The rows (x, y) whose bit
/// 8 x + y is set in `skipRows` are left alone (kernel splats only: settled voxels,
/// vdb/InteriorLeaves.h).
using AddSplatFn = void (*)(const Splat& s, const IndexBox& box, const openvdb::Coord& origin, double voxel,
                            std::uint64_t skipRows, float* buf);

/// A kernel splat from its per-splat setup (vdb/KernelSetup.h, made once per splat at this
/// `voxel`): the same values as AddSplatFn for that splat, without redoing the setup per leaf.
using AddKernelFn = void (*)(const KernelSetup& s, const IndexBox& box, const openvdb::Coord& origin, double voxel,
                             std::uint64_t skipRows, float* buf);

/// The rows one voxel at a time (any target).
void addSplatScalar(const Splat& s, const IndexBox& box, const openvdb::Coord& origin, double voxel,
                    std::uint64_t skipRows, float* buf);

/// The rows in the instruction set usableRowCode(code) (vdb/RowCode.h); every version gives the
/// same bits (tested).
AddSplatFn selectAddSplat(RowCode code);
/// The kernel splats alone, in the instruction set usableRowCode(code).
AddKernelFn selectAddKernel(RowCode code);

}  // namespace aniso::raster
