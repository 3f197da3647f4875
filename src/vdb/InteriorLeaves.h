// Settled and interior leaves, the work the rasteriser (vdb/RasteriseField.h) skips inside
// Wang's constant fill: a leaf of constant splats only that is deep inside becomes one tile, and
// the kernel rows of voxels settled above iso are not evaluated. Both leave the mesh unchanged.
#pragma once

#include "vdb/LeafBins.h"

#include <cstdint>
#include <vector>

namespace aniso::raster {

/// The tile value of a deep-interior leaf at `origin` touched by the constant splats
/// fs.splats[*first .. *last) only, or 0 when the leaf must be evaluated voxel by voxel: the field
/// of the constant splats at the leaf's centre or at one of its 8 corner voxels is not above
/// `above` (`voxelSize` in world units).
float deepInteriorValue(const FieldSplats& fs, const std::uint32_t* first, const std::uint32_t* last,
                        const openvdb::Coord& origin, double voxelSize, double above);

/// The rows (bit 8 x + y) of a leaf whose 8 voxels are above iso with their 26 neighbours, from
/// m[x + 1][y + 1] bit z + 1: voxel (x, y, z) of the 10^3 block around the leaf is above iso
/// (an erosion by the 3^3 box, one axis after the other).
std::uint64_t erodedRows(const std::uint16_t (&m)[10][10]);

/// The rows (bit 8 x + y) of leaf L whose 8 voxels are settled: the voxel and its 26 neighbours
/// all hold a constant fill above `iso` (leaves[k]: the values after the constant splats, or
/// nullptr; tiles[k] > 0: a deep-interior tile, which counts as above; a voxel of no leaf counts
/// as below). Kernels only add to the field (rounding is monotonic), so a settled voxel stays
/// inside, and every cell of the mesher that has it as a corner has all its corners inside: its
/// value cannot move the surface, and its kernel rows can be skipped. leaves[L] must exist.
std::uint64_t settledRows(const LeafBins& bins, std::size_t L, const std::vector<LeafT*>& leaves,
                          const std::vector<float>& tiles, float iso);

}  // namespace aniso::raster
