// Leaf binning, the first pass of the rasteriser (vdb/RasteriseField.h): each splat's voxel-index
// box, the 8^3-voxel leaves it touches, and for every leaf the splats touching it, in splat order.
#pragma once

#include "surface/FieldSplats.h"

#include <openvdb/openvdb.h>

#include <cstdint>
#include <limits>
#include <vector>

namespace aniso::raster {

using LeafT = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafDim = int(LeafT::DIM);  // 8
constexpr int kLeafLog2 = int(LeafT::LOG2DIM);
constexpr int kKeyBits = 21;
constexpr std::int64_t kKeyMax = (std::int64_t(1) << kKeyBits) - 1;
// VDB index coordinates are 32-bit; keep a margin for the narrow band and the mesher.
constexpr double kIndexLimit = double(std::numeric_limits<std::int32_t>::max()) - 4096.0;

/// Voxel-index bounding box of a splat (inclusive): 32-bit, VDB's index range (splatBox keeps
/// within kIndexLimit), 24 bytes a splat.
struct IndexBox {
    std::int32_t lo[3], hi[3];
};

/// The voxel-index box of a splat: the voxels whose centres lie within its half extents
/// (`invVoxel` = 1 / voxel size in world units). Throws UsageError beyond the 32-bit index range.
IndexBox splatBox(const Splat& s, double invVoxel);

inline std::int64_t leafOf(std::int64_t v) { return v >> kLeafLog2; }  // arithmetic shift = floor(v / 8)

/// The number of leaves a box touches (a double: no overflow for absurd boxes, which the pair
/// budget then refuses; exact up to 2^53).
inline double leavesOf(const IndexBox& b) {
    double count = 1;
    for (int a = 0; a < 3; ++a) count *= double(leafOf(b.hi[a]) - leafOf(b.lo[a]) + 1);
    return count;
}

/// Calls fn(lx, ly, lz) for every leaf (in leaf coordinates, index / 8) the box touches, x, then y, then z.
template <class Fn>
inline void forEachLeafOf(const IndexBox& b, Fn&& fn) {
    for (std::int64_t lx = leafOf(b.lo[0]); lx <= leafOf(b.hi[0]); ++lx)
        for (std::int64_t ly = leafOf(b.lo[1]); ly <= leafOf(b.hi[1]); ++ly)
            for (std::int64_t lz = leafOf(b.lo[2]); lz <= leafOf(b.hi[2]); ++lz) fn(lx, ly, lz);
}

/// The splats touching each leaf: leaf origins in ascending (x, y, z) leaf order, and for leaf L
/// the splat indices splat[start[L] .. start[L + 1]) in ascending order (deterministic sums).
struct LeafBins {
    std::vector<openvdb::Coord> origin;
    std::vector<std::size_t> start;
    std::vector<std::uint32_t> splat;
};

/// Which splats binSplatsByLeaf bins: all (kind null), or those i with kind[i] == wanted; with
/// originsOnly, the leaves they touch (LeafBins::origin) without the splat lists.
struct SplatSubset {
    const std::uint8_t* kind = nullptr;
    std::uint8_t wanted = 0;
    bool originsOnly = false;
    bool contains(std::size_t i) const { return kind == nullptr || kind[i] == wanted; }
};

/// Bins the (leaf, splat) pairs of the splats of `subset` in `boxes`, whose leaves lie in
/// [leafLo, leafHi] (leaf coordinates) and number `pairCount` in all (the sum of leavesOf over the
/// subset). Where the leaves' bounding box has at most 8 cells per pair, a counting sort over that
/// box (4 bytes a cell and chunk: memory bounded by the work); otherwise (a sparse scene: two
/// droplets far apart) a sort of (key, splat) pairs. Both give the same bins, whatever the thread
/// count.
LeafBins binSplatsByLeaf(const std::vector<IndexBox>& boxes, const std::int64_t leafLo[3],
                         const std::int64_t leafHi[3], std::size_t pairCount, const SplatSubset& subset = {});

/// Adds to `bins` the leaves of `more` (origins ascending, like bins.origin) it lacks, with no
/// splats, keeping bins.origin ascending; returns, for every leaf of the result, 1 where it is a
/// leaf of `more`.
std::vector<std::uint8_t> addLeaves(LeafBins& bins, const std::vector<openvdb::Coord>& more);

}  // namespace aniso::raster
