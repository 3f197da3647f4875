// bucketByLeaf: every (leaf, item) pair whose voxel box meets the leaf, once, items ascending,
// against a brute-force reference, for boxes across leaf borders, negative and far coordinates,
// and the same for any thread count and either path (a dense array of a compact set's leaves,
// coarse trees for a sparse one).
#include "vdb/LeafBuckets.h"

#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <vector>

using namespace aniso;

namespace {

std::vector<openvdb::CoordBBox> randomBoxes(std::size_t n, int offset) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> at(-40, 40), size(0, 11);
    std::vector<openvdb::CoordBBox> boxes;
    for (std::size_t i = 0; i < n; ++i) {
        const openvdb::Coord lo(at(rng) + offset, at(rng) - offset, at(rng));
        boxes.emplace_back(lo, lo.offsetBy(size(rng), size(rng), size(rng)));
    }
    return boxes;
}

/// leaf origin -> its items, by testing every item against every leaf of its box.
std::map<openvdb::Coord, std::vector<std::uint32_t>> reference(const std::vector<openvdb::CoordBBox>& boxes) {
    std::map<openvdb::Coord, std::vector<std::uint32_t>> out;
    for (std::size_t i = 0; i < boxes.size(); ++i)
        for (int x = boxes[i].min().x(); x <= boxes[i].max().x(); ++x)
            for (int y = boxes[i].min().y(); y <= boxes[i].max().y(); ++y)
                for (int z = boxes[i].min().z(); z <= boxes[i].max().z(); ++z) {
                    auto& items = out[openvdb::Coord(x, y, z) & ~7];
                    if (items.empty() || items.back() != i) items.push_back(std::uint32_t(i));
                }
    return out;
}

std::map<openvdb::Coord, std::vector<std::uint32_t>> asMap(const LeafBuckets& b) {
    std::map<openvdb::Coord, std::vector<std::uint32_t>> out;
    EXPECT_EQ(b.start.size(), b.leafCount() + 1);
    for (std::size_t g = 0; g < b.leafCount(); ++g) {
        EXPECT_EQ(out.count(b.leafOrigins[g]), 0u) << "a leaf listed twice";
        out[b.leafOrigins[g]].assign(b.items.begin() + std::ptrdiff_t(b.start[g]), b.items.begin() + std::ptrdiff_t(b.start[g + 1]));
    }
    return out;
}

}  // namespace

TEST(LeafBuckets, EveryLeafOfEveryBoxOnceWithItsItemsAscending) {
    for (const int offset : {0, 800000}) {
        const auto boxes = randomBoxes(5000, offset);
        const LeafBuckets b = bucketByLeaf(boxes.size(), [&](std::size_t i) { return boxes[i]; });
        EXPECT_EQ(asMap(b), reference(boxes)) << "offset " << offset;
    }
}

TEST(LeafBuckets, SameForAnyThreadCount) {
    const auto boxes = randomBoxes(20000, 3);
    auto run = [&](int threads) {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
        return bucketByLeaf(boxes.size(), [&](std::size_t i) { return boxes[i]; });
    };
    const LeafBuckets one = run(1), two = run(2);
    EXPECT_EQ(one.leafOrigins, two.leafOrigins);
    EXPECT_EQ(one.start, two.start);
    EXPECT_EQ(one.items, two.items);
}

TEST(LeafBuckets, NoItemsNoLeaves) {
    const LeafBuckets b = bucketByLeaf(0, [](std::size_t) { return openvdb::CoordBBox(); });
    EXPECT_EQ(b.leafCount(), 0u);
    EXPECT_EQ(b.start, std::vector<std::size_t>{0});
    EXPECT_TRUE(b.items.empty());
}

TEST(LeafBuckets, SparseBoxesGiveTheCompactOnesResultInTheSameOrder) {
    // 5000 boxes in ~11^3 leaves take the dense path; one more box 2^20 leaves away makes the
    // bounds far larger than the item count (the coarse trees): the first boxes' leaves, items
    // and leaf order must not change, and the far box must be the last leaf's only item.
    const auto compact = randomBoxes(5000, 0);
    auto sparse = compact;
    const openvdb::Coord far(8 << 20, 8 << 20, 8 << 20);
    sparse.emplace_back(far, far.offsetBy(3));
    const LeafBuckets a = bucketByLeaf(compact.size(), [&](std::size_t i) { return compact[i]; });
    const LeafBuckets b = bucketByLeaf(sparse.size(), [&](std::size_t i) { return sparse[i]; });
    EXPECT_EQ(asMap(b), reference(sparse));
    ASSERT_EQ(b.leafCount(), a.leafCount() + 1);
    EXPECT_EQ(std::vector<openvdb::Coord>(b.leafOrigins.begin(), b.leafOrigins.end() - 1), a.leafOrigins);
    EXPECT_EQ(std::vector<std::size_t>(b.start.begin(), b.start.end() - 1), a.start);
    EXPECT_EQ(std::vector<std::uint32_t>(b.items.begin(), b.items.end() - 1), a.items);
    EXPECT_EQ(b.leafOrigins.back(), far);
    EXPECT_EQ(b.items.back(), std::uint32_t(compact.size()));
}
