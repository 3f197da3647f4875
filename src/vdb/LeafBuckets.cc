#include "vdb/LeafBuckets.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <memory>

namespace aniso {

namespace {

constexpr int kLeafLog2 = 3;  // openvdb leaves are 8^3 voxels
using Range = tbb::blocked_range<std::size_t>;

/// Calls f(c) for every coarse coordinate (one a leaf) of box.
template <typename F>
void forEachLeaf(const openvdb::CoordBBox& box, F&& f) {
    for (int x = box.min().x(); x <= box.max().x(); ++x)
        for (int y = box.min().y(); y <= box.max().y(); ++y)
            for (int z = box.min().z(); z <= box.max().z(); ++z) f(openvdb::Coord(x, y, z));
}

}  // namespace

LeafBuckets bucketByLeaf(std::size_t count, const std::function<openvdb::CoordBBox(std::size_t)>& voxelBox) {
    // Each item's box in leaf units (one coarse voxel a leaf; >> is a floor division).
    std::vector<openvdb::CoordBBox> boxes(count);
    tbb::parallel_for(Range(0, count), [&](const Range& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) boxes[i] = voxelBox(i) >> kLeafLog2;
    });

    // The leaves: the union of per-thread coarse topologies (a union: independent of the split).
    tbb::enumerable_thread_specific<openvdb::MaskTree> partial;
    tbb::parallel_for(Range(0, count), [&](const Range& r) {
        openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(partial.local());
        for (std::size_t i = r.begin(); i != r.end(); ++i)
            forEachLeaf(boxes[i], [&](const openvdb::Coord& c) { acc.setValueOn(c); });
    });
    openvdb::Int32Tree index(-1);  // coarse voxel -> leaf number
    for (const auto& t : partial) index.topologyUnion(t);

    LeafBuckets out;
    std::int32_t leafCount = 0;
    for (auto it = index.beginValueOn(); it; ++it) {
        it.setValue(leafCount++);
        const openvdb::Coord c = it.getCoord();
        out.leafOrigins.emplace_back(c.x() * 8, c.y() * 8, c.z() * 8);
    }

    // Counts, prefix sums, then each item at its leaf's cursor; sorted within each leaf.
    const auto forEachPair = [&](auto&& f) {
        tbb::parallel_for(Range(0, count), [&](const Range& r) {
            openvdb::tree::ValueAccessor<const openvdb::Int32Tree> acc(index);
            for (std::size_t i = r.begin(); i != r.end(); ++i)
                forEachLeaf(boxes[i], [&](const openvdb::Coord& c) { f(std::size_t(acc.getValue(c)), i); });
        });
    };
    const auto cursor = std::make_unique<std::atomic<std::size_t>[]>(std::size_t(leafCount));
    for (std::int32_t g = 0; g < leafCount; ++g) cursor[g].store(0, std::memory_order_relaxed);
    forEachPair([&](std::size_t g, std::size_t) { cursor[g].fetch_add(1, std::memory_order_relaxed); });
    out.start.resize(std::size_t(leafCount) + 1, 0);
    for (std::int32_t g = 0; g < leafCount; ++g) {
        out.start[g + 1] = out.start[g] + cursor[g].load(std::memory_order_relaxed);
        cursor[g].store(out.start[g], std::memory_order_relaxed);
    }
    out.items.resize(out.start.back());
    forEachPair([&](std::size_t g, std::size_t i) {
        out.items[cursor[g].fetch_add(1, std::memory_order_relaxed)] = std::uint32_t(i);
    });
    tbb::parallel_for(Range(0, std::size_t(leafCount)), [&](const Range& r) {
        for (std::size_t g = r.begin(); g != r.end(); ++g)
            std::sort(out.items.begin() + std::ptrdiff_t(out.start[g]), out.items.begin() + std::ptrdiff_t(out.start[g + 1]));
    });
    return out;
}

}  // namespace aniso
