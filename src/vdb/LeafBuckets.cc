#include "vdb/LeafBuckets.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <memory>

namespace aniso {

namespace {

constexpr std::size_t kLeafLog2 = 3;  // openvdb leaves are 8^3 voxels
using Range = tbb::blocked_range<std::size_t>;
using openvdb::Coord;
using openvdb::CoordBBox;

/// Calls f(c) for every coarse coordinate (one a leaf) of box.
template <typename F>
void forEachLeaf(const CoordBBox& box, F&& f) {
    for (int x = box.min().x(); x <= box.max().x(); ++x)
        for (int y = box.min().y(); y <= box.max().y(); ++y)
            for (int z = box.min().z(); z <= box.max().z(); ++z) f(Coord(x, y, z));
}

/// The leaves met, numbered in the order of an Int32Tree's active values over their coarse
/// coordinates (the order of both paths below): out.leafOrigins, and f(c, g) for each.
template <typename F>
void numberLeaves(openvdb::Int32Tree& index, LeafBuckets& out, F&& f) {
    std::int32_t g = 0;
    for (auto it = index.beginValueOn(); it; ++it, ++g) {
        it.setValue(g);
        const Coord c = it.getCoord();
        out.leafOrigins.emplace_back(c.x() * 8, c.y() * 8, c.z() * 8);
        f(c, std::size_t(g));
    }
}

/// Every (leaf, item) pair in a dense array of the coarse cells of `bounds` (at most as many
/// as items, 4 B a cell): a count a cell, the leaves numbered, then each item at its leaf's
/// cursor, serially in item order (so ascending, with no sort and the same for any thread count).
LeafBuckets bucketDense(const std::vector<CoordBBox>& boxes, const CoordBBox& bounds) {
    const Coord lo = bounds.min(), dim = bounds.dim();
    const std::size_t sy = std::size_t(dim.y()), sz = std::size_t(dim.z());
    std::vector<std::uint32_t> cell(std::size_t(dim.x()) * sy * sz, 0);
    const auto cellOf = [&](const Coord& c) {
        return (std::size_t(c.x() - lo.x()) * sy + std::size_t(c.y() - lo.y())) * sz + std::size_t(c.z() - lo.z());
    };
    const auto forEachCell = [&](const CoordBBox& box, auto&& f) {
        for (int x = box.min().x(); x <= box.max().x(); ++x)
            for (int y = box.min().y(); y <= box.max().y(); ++y) {
                const std::size_t row = cellOf(Coord(x, y, box.min().z()));
                for (int z = 0; z <= box.max().z() - box.min().z(); ++z) f(row + std::size_t(z));
            }
    };
    for (const CoordBBox& b : boxes) forEachCell(b, [&](std::size_t k) { ++cell[k]; });

    openvdb::Int32Tree index(-1);
    {
        openvdb::tree::ValueAccessor<openvdb::Int32Tree> acc(index);
        for (std::size_t k = 0; k < cell.size(); ++k)
            if (cell[k] != 0) {
                const std::size_t z = k % sz, y = (k / sz) % sy, x = k / (sz * sy);
                acc.setValueOn(lo.offsetBy(int(x), int(y), int(z)));
            }
    }
    LeafBuckets out;
    out.start.push_back(0);
    numberLeaves(index, out, [&](const Coord& c, std::size_t g) {
        std::uint32_t& k = cell[cellOf(c)];
        out.start.push_back(out.start.back() + k);
        k = std::uint32_t(g);  // from here on: the cell's leaf number
    });
    std::vector<std::size_t> cursor(out.start.begin(), out.start.end() - 1);
    out.items.resize(out.start.back());
    for (std::size_t i = 0; i < boxes.size(); ++i)
        forEachCell(boxes[i], [&](std::size_t k) { out.items[cursor[cell[k]]++] = std::uint32_t(i); });
    return out;
}

/// The same for sparse items (a dense array would be larger than the item count): the union
/// of per-thread coarse topologies, counts with atomics, prefix sums, each item placed at its
/// leaf's cursor in parallel, then each leaf's items sorted.
LeafBuckets bucketSparse(const std::vector<CoordBBox>& boxes) {
    const std::size_t count = boxes.size();
    tbb::enumerable_thread_specific<openvdb::MaskTree> partial;
    tbb::parallel_for(Range(0, count), [&](const Range& r) {
        openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(partial.local());
        for (std::size_t i = r.begin(); i != r.end(); ++i) forEachLeaf(boxes[i], [&](const Coord& c) { acc.setValueOn(c); });
    });
    openvdb::Int32Tree index(-1);  // coarse voxel -> leaf number (a union: independent of the split)
    for (const auto& t : partial) index.topologyUnion(t);

    LeafBuckets out;
    numberLeaves(index, out, [](const Coord&, std::size_t) {});
    const std::size_t leafCount = out.leafCount();

    const auto forEachPair = [&](auto&& f) {
        tbb::parallel_for(Range(0, count), [&](const Range& r) {
            openvdb::tree::ValueAccessor<const openvdb::Int32Tree> acc(index);
            for (std::size_t i = r.begin(); i != r.end(); ++i)
                forEachLeaf(boxes[i], [&](const Coord& c) { f(std::size_t(acc.getValue(c)), i); });
        });
    };
    const auto cursor = std::make_unique<std::atomic<std::size_t>[]>(leafCount);
    for (std::size_t g = 0; g < leafCount; ++g) cursor[g].store(0, std::memory_order_relaxed);
    forEachPair([&](std::size_t g, std::size_t) { cursor[g].fetch_add(1, std::memory_order_relaxed); });
    out.start.resize(leafCount + 1, 0);
    for (std::size_t g = 0; g < leafCount; ++g) {
        out.start[g + 1] = out.start[g] + cursor[g].load(std::memory_order_relaxed);
        cursor[g].store(out.start[g], std::memory_order_relaxed);
    }
    out.items.resize(out.start.back());
    forEachPair([&](std::size_t g, std::size_t i) {
        out.items[cursor[g].fetch_add(1, std::memory_order_relaxed)] = std::uint32_t(i);
    });
    tbb::parallel_for(Range(0, leafCount), [&](const Range& r) {
        for (std::size_t g = r.begin(); g != r.end(); ++g)
            std::sort(out.items.begin() + std::ptrdiff_t(out.start[g]), out.items.begin() + std::ptrdiff_t(out.start[g + 1]));
    });
    return out;
}

}  // namespace

LeafBuckets bucketByLeaf(std::size_t count, const std::function<CoordBBox(std::size_t)>& voxelBox) {
    // Each item's box in leaf units (one coarse voxel a leaf; >> is a floor division), and
    // the bounds of the non-empty ones.
    std::vector<CoordBBox> boxes(count);
    tbb::enumerable_thread_specific<CoordBBox> partialBounds;
    tbb::parallel_for(Range(0, count), [&](const Range& r) {
        CoordBBox& bounds = partialBounds.local();
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            boxes[i] = voxelBox(i) >> kLeafLog2;
            if (!boxes[i].empty()) bounds.expand(boxes[i]);
        }
    });
    CoordBBox bounds;
    for (const CoordBBox& b : partialBounds) bounds.expand(b);
    if (bounds.empty()) {
        LeafBuckets out;
        out.start.push_back(0);
        return out;
    }
    const double cells = double(bounds.dim().x()) * double(bounds.dim().y()) * double(bounds.dim().z());
    return cells <= double(std::max<std::size_t>(count, 4096)) ? bucketDense(boxes, bounds) : bucketSparse(boxes);
}

}  // namespace aniso
