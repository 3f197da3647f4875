// Items (triangles, boxes) bucketed by the 8^3-voxel leaves their voxel boxes meet, without a
// global sort: a coarse tree numbers the leaves, counts and prefix sums place the items.
#pragma once

#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace aniso {

/// The items of each leaf, as compressed rows: leaf g (origin leafOrigins[g], voxel index
/// coordinates, multiples of 8) holds items[start[g] .. start[g + 1]), in ascending order.
struct LeafBuckets {
    std::vector<openvdb::Coord> leafOrigins;
    std::vector<std::size_t> start;  ///< leafCount() + 1 entries
    std::vector<std::uint32_t> items;
    std::size_t leafCount() const { return leafOrigins.size(); }
};

/// Buckets items 0 .. count - 1 (count < 2^32) by the leaves that item i's voxel box
/// voxelBox(i) (inclusive, index coordinates) meets. Parallel (TBB), linear in the number of
/// (leaf, item) pairs; the result is the same for any thread count. voxelBox is called once
/// an item, from several threads. Where the items' leaves lie in a box of at most
/// max(count, 4096) leaves (a mesh's triangles), the pairs are counted and placed in a dense
/// array of that box (4 B a leaf, serial passes of a few instructions a pair); else through
/// coarse trees (parallel).
LeafBuckets bucketByLeaf(std::size_t count, const std::function<openvdb::CoordBBox(std::size_t)>& voxelBox);

}  // namespace aniso
