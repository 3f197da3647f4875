#include "vdb/LeafBins.h"

#include "core/Errors.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace aniso::raster {

IndexBox splatBox(const Splat& s, double invVoxel) {
    IndexBox b;
    for (int a = 0; a < 3; ++a) {
        const double c = s.centre[a] * invVoxel, e = double(s.halfExtent[a]) * invVoxel;
        if (!(std::fabs(c) + e < kIndexLimit))
            throw UsageError("particle at " + std::to_string(s.centre[a]) + " (axis " + std::to_string(a) +
                             ") is beyond the 32-bit VDB index range at voxel size " +
                             std::to_string(1.0 / invVoxel) + ": |position| / voxel must stay below 2^31");
        b.lo[a] = std::int32_t(std::ceil(c - e));
        b.hi[a] = std::int32_t(std::floor(c + e));
    }
    return b;
}

LeafBins binSplatsByLeaf(const std::vector<IndexBox>& boxes, const std::int64_t leafLo[3],
                         const std::int64_t leafHi[3], std::size_t pairCount, const SplatSubset& subset) {
    const std::int64_t dim[3] = {leafHi[0] - leafLo[0] + 1, leafHi[1] - leafLo[1] + 1, leafHi[2] - leafLo[2] + 1};
    const double cells = double(dim[0]) * double(dim[1]) * double(dim[2]);
    LeafBins bins;
    if (!subset.originsOnly) bins.splat.resize(pairCount);
    auto originOf = [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
        return openvdb::Coord(int(lx * kLeafDim), int(ly * kLeafDim), int(lz * kLeafDim));
    };
    // Splats in C contiguous chunks, counted and filled in parallel: cell c holds chunk 0's
    // splats, then chunk 1's, ...: ascending whatever C is (C only bounds the memory).
    std::size_t chunks = std::min<std::size_t>(
        {8, std::size_t(std::max(1, tbb::this_task_arena::max_concurrency())), (boxes.size() + 4095) / 4096 + 1});
    const double budget = 8.0 * double(pairCount) + 4096.0;  // cells x chunks
    while (chunks > 1 && cells * double(chunks) > budget) --chunks;
    if (cells * double(chunks) <= budget && pairCount < std::size_t(UINT32_MAX)) {
        auto cellOf = [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
            return std::size_t(((lx - leafLo[0]) * dim[1] + (ly - leafLo[1])) * dim[2] + (lz - leafLo[2]));
        };
        const std::size_t perChunk = (boxes.size() + chunks - 1) / chunks;
        std::vector<std::vector<std::uint32_t>> slot(chunks, std::vector<std::uint32_t>(std::size_t(cells), 0));
        tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
            const std::size_t end = std::min(boxes.size(), (k + 1) * perChunk);
            for (std::size_t i = k * perChunk; i < end; ++i)
                if (subset.contains(i))
                    forEachLeafOf(boxes[i], [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
                        ++slot[k][cellOf(lx, ly, lz)];
                    });
        });
        std::size_t total = 0;  // counts -> first write position of each chunk in each cell
        for (std::int64_t lx = leafLo[0]; lx <= leafHi[0]; ++lx)
            for (std::int64_t ly = leafLo[1]; ly <= leafHi[1]; ++ly)
                for (std::int64_t lz = leafLo[2]; lz <= leafHi[2]; ++lz) {
                    const std::size_t c = cellOf(lx, ly, lz), before = total;
                    for (std::size_t k = 0; k < chunks; ++k) {
                        const std::uint32_t n = slot[k][c];
                        slot[k][c] = std::uint32_t(total);
                        total += n;
                    }
                    if (total == before) continue;
                    bins.origin.push_back(originOf(lx, ly, lz));
                    bins.start.push_back(before);
                }
        bins.start.push_back(total);
        if (subset.originsOnly) return bins;
        tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
            const std::size_t end = std::min(boxes.size(), (k + 1) * perChunk);
            for (std::size_t i = k * perChunk; i < end; ++i)
                if (subset.contains(i))
                    forEachLeafOf(boxes[i], [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
                        bins.splat[slot[k][cellOf(lx, ly, lz)]++] = std::uint32_t(i);
                    });
        });
        return bins;
    }
    // Sparse: sort (key, splat) pairs, keys = leaf coordinates relative to the lowest leaf.
    auto keyOf = [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
        return (std::uint64_t(lx - leafLo[0]) << (2 * kKeyBits)) | (std::uint64_t(ly - leafLo[1]) << kKeyBits) |
               std::uint64_t(lz - leafLo[2]);
    };
    std::vector<std::uint64_t> offsets(boxes.size() + 1, 0);
    for (std::size_t i = 0; i < boxes.size(); ++i)
        offsets[i + 1] = offsets[i] + (subset.contains(i) ? std::uint64_t(leavesOf(boxes[i])) : 0);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs(pairCount);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, boxes.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
            if (!subset.contains(i)) continue;
            std::uint64_t w = offsets[i];
            forEachLeafOf(boxes[i], [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
                pairs[w++] = {keyOf(lx, ly, lz), std::uint32_t(i)};
            });
        }
    });
    tbb::parallel_sort(pairs.begin(), pairs.end());  // a total order: deterministic
    const std::uint64_t mask = (std::uint64_t(1) << kKeyBits) - 1;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
        const std::uint64_t key = pairs[p].first;
        if (p == 0 || key != pairs[p - 1].first) {
            bins.origin.push_back(originOf(std::int64_t(key >> (2 * kKeyBits)) + leafLo[0],
                                           std::int64_t((key >> kKeyBits) & mask) + leafLo[1],
                                           std::int64_t(key & mask) + leafLo[2]));
            bins.start.push_back(p);
        }
        if (!subset.originsOnly) bins.splat[p] = pairs[p].second;
    }
    bins.start.push_back(pairs.size());
    return bins;
}

std::vector<std::uint8_t> addLeaves(LeafBins& bins, const std::vector<openvdb::Coord>& more) {
    const std::size_t own = bins.origin.size();
    std::vector<openvdb::Coord> origin;
    std::vector<std::size_t> start;
    std::vector<std::uint8_t> inMore;
    origin.reserve(own + more.size());
    start.reserve(own + more.size() + 1);
    inMore.reserve(own + more.size());
    std::size_t a = 0, b = 0;
    while (a < own || b < more.size()) {
        const bool takeOwn = a < own && (b == more.size() || !(more[b] < bins.origin[a]));
        const bool inBoth = takeOwn && b < more.size() && more[b] == bins.origin[a];
        if (takeOwn) {
            origin.push_back(bins.origin[a]);
            start.push_back(bins.start[a]);
            ++a;
        } else {
            origin.push_back(more[b]);
            start.push_back(bins.start[a]);  // an empty range: no splats of its own
        }
        inMore.push_back(std::uint8_t(!takeOwn || inBoth));
        if (!takeOwn || inBoth) ++b;
    }
    start.push_back(bins.start[own]);
    bins.origin = std::move(origin);
    bins.start = std::move(start);
    return inMore;
}

}  // namespace aniso::raster
