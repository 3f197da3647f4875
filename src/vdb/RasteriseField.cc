#include "vdb/RasteriseField.h"

#include "core/Errors.h"
#include "vdb/InteriorLeaves.h"
#include "vdb/LeafBins.h"
#include "vdb/SplatRows.h"
#include "vdb/SurfaceGrids.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace aniso {

openvdb::math::Transform::Ptr surfaceTransform(double voxelSize) {
    return openvdb::math::Transform::createLinearTransform(voxelSize);
}

namespace {

/// "0.0125", "2.63e+11": a count or a length for a message (3 significant digits, no "%f" tail).
std::string formatCount(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", value);
    return text;
}

/// Switches on the voxels of `leaf` whose value is above 0 (the mask a word of 64 voxels at a
/// time: 4 compares an SSE2 instruction); false when none is.
bool activatePositive(raster::LeafT& leaf) {
    const float* v = leaf.buffer().data();
    auto& mask = leaf.getValueMask();
    std::uint64_t any = 0;
    for (openvdb::Index w = 0; w < raster::LeafT::SIZE / 64; ++w, v += 64) {
        std::uint64_t bits = 0;
#if defined(__SSE2__)
        for (int j = 0; j < 64; j += 4)
            bits |= std::uint64_t(_mm_movemask_ps(_mm_cmpgt_ps(_mm_loadu_ps(v + j), _mm_setzero_ps()))) << j;
#else
        for (int j = 0; j < 64; ++j) bits |= std::uint64_t(v[j] > 0.0f) << j;
#endif
        mask.getWord<std::uint64_t>(w) = bits;
        any |= bits;
    }
    return any != 0;
}

}  // namespace

// The driver: boxes and the memory guards, leaf binning (LeafBins), the constant fill and the
// deep-interior tiles, the settled rows (InteriorLeaves), the kernel rows (SplatRows), the tree.
openvdb::FloatGrid::Ptr rasteriseField(const FieldSplats& fs, const RasteriseOptions& o, SurfaceSize* size) {
    using namespace raster;
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
    grid->setTransform(surfaceTransform(o.voxelSize));
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->setName("density");
    const std::size_t n = fs.splats.size();
    if (n == 0) return grid;
    const double invVoxel = 1.0 / o.voxelSize;

    // 1. Index boxes, the leaf range and the number of (leaf, splat) pairs.
    std::vector<IndexBox> boxes(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) boxes[i] = splatBox(fs.splats[i], invVoxel);
    });
    // The splats' kinds: 1 a kernel splat (pass 3), 0 a constant one (the fill, pass 1).
    std::vector<std::uint8_t> kind(n);
    for (std::size_t i = 0; i < n; ++i) kind[i] = std::uint8_t(!fs.splats[i].constant);
    std::int64_t leafLo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, leafHi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
    double visits = 0, kernelVisits = 0;  // (leaf, splat) pairs: all, of the kernel splats
    for (std::size_t i = 0; i < n; ++i) {
        const IndexBox& b = boxes[i];
        for (int a = 0; a < 3; ++a) {
            leafLo[a] = std::min(leafLo[a], leafOf(b.lo[a]));
            leafHi[a] = std::max(leafHi[a], leafOf(b.hi[a]));
        }
        const double v = leavesOf(b);
        visits += v;
        if (kind[i]) kernelVisits += v;
    }
    // About 64 splats touch a leaf where kernels overlap most: the pairs follow --max-voxels, at
    // most 4e8 (8 GB) whatever it says; the memory guard sees them first.
    SurfaceSize need;
    need.particles = n;
    need.leafVisits = visits;
    need.levelSet = o.levelSet;
    checkSurfaceMemory(need, o.memoryLimitBytes);
    const double maxVisits = std::min(4.0e8, std::max(1.0e6, 64.0 * o.maxVoxels / 512.0));
    if (visits > maxVisits)
        throw MemoryLimitError("voxel size " + formatCount(o.voxelSize) + " is too small for these particles: " +
                               formatCount(visits) + " leaf visits (limit " + formatCount(maxVisits) +
                               ", from the voxel cap " + formatCount(o.maxVoxels) + "); use a larger voxel size");
    for (int a = 0; a < 3; ++a)
        if (leafHi[a] - leafLo[a] > kKeyMax)
            throw UsageError("the fluid spans more than " + std::to_string(kKeyMax * kLeafDim) +
                             " voxels along an axis at voxel size " + std::to_string(o.voxelSize) +
                             "; use a larger --voxel-size");
    // 2.-3. Every leaf (the leaves of either kind of splat), the constant splats of each in splat
    //    order; the memory guard with the allocated voxels. The kernel splats' lists are binned
    //    after pass 2, once the constant splats' are freed: the two are never resident together
    //    with the leaves (on fluid_cube f8 the constant splats' are 78 % of the pairs).
    const std::size_t kernelPairs = std::size_t(kernelVisits), constantPairs = std::size_t(visits) - kernelPairs;
    SplatSubset kernelSplats{kind.data(), 1, true};
    LeafBins bins = binSplatsByLeaf(boxes, leafLo, leafHi, constantPairs, SplatSubset{kind.data(), 0, false});
    const std::vector<std::uint8_t> hasKernels =  // 1: the leaf waits for pass 3
        addLeaves(bins, binSplatsByLeaf(boxes, leafLo, leafHi, kernelPairs, kernelSplats).origin);
    const std::size_t leafCount = bins.origin.size();
    auto splatsOf = [&](std::size_t L) {  // the constant splats of leaf L (pass 1)
        return std::make_pair(bins.splat.data() + bins.start[L], bins.splat.data() + bins.start[L + 1]);
    };
    const std::size_t kernelLeaves = std::size_t(std::count(hasKernels.begin(), hasKernels.end(), std::uint8_t(1)));
    need.allocatedVoxels = double(leafCount) * 512.0;
    need.kernelVoxels = double(kernelLeaves) * 512.0;
    if (size) *size = need;
    if (need.allocatedVoxels > o.maxVoxels)
        throw MemoryLimitError("the colour field would allocate " + formatCount(need.allocatedVoxels) +
                               " voxels (the voxel cap is " + formatCount(o.maxVoxels) + "); use a larger voxel size");
    checkSurfaceMemory(need, o.memoryLimitBytes);

    // 4. Pass 1, per leaf in parallel: a leaf of constant splats only is a deep-interior tile
    //    or is summed whole; otherwise its constant splats (the L/N fill) are summed first, in
    //    index order, and its 512 values kept for the kernels of pass 3.
    std::vector<LeafT*> leaves(leafCount, nullptr);
    std::vector<float> tiles(leafCount, 0.0f);  // > 0: the leaf is a deep-interior tile
    const AddSplatFn addSplat = selectAddSplat(o.simdRows);
    // Interruption: a range of leaves asks the host and, told to stop, skips its work (and so do
    // the ranges after it); the leaves made so far are freed before Interrupted is thrown.
    std::atomic<bool> stop{false};
    const auto stopping = [&] {
        if (!stop.load(std::memory_order_relaxed) && o.interrupt && *o.interrupt && (*o.interrupt)()) stop = true;
        return stop.load(std::memory_order_relaxed);
    };
    const auto throwIfStopped = [&] {
        if (!stop) return;
        for (LeafT* leaf : leaves) delete leaf;
        throw Interrupted("interrupted during rasterise");
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount, 4), [&](const tbb::blocked_range<std::size_t>& r) {
        if (stopping()) return;
        float buf[LeafT::SIZE];
        for (std::size_t L = r.begin(); L < r.end(); ++L) {
            const openvdb::Coord& origin = bins.origin[L];
            const auto [first, last] = splatsOf(L);
            const bool kernels = hasKernels[L] != 0;
            if (!kernels && std::isfinite(o.interiorTileAbove)) {
                const float tile = deepInteriorValue(fs, first, last, origin, o.voxelSize, o.interiorTileAbove);
                if (tile > 0.0f) { tiles[L] = tile; continue; }
            }
            std::fill(buf, buf + LeafT::SIZE, 0.0f);
            for (const std::uint32_t* i = first; i != last; ++i)
                addSplat(fs.splats[*i], boxes[*i], origin, o.voxelSize, 0, buf);
            if (kernels) {
                leaves[L] = new LeafT(origin, 0.0f, false);
                std::copy(buf, buf + LeafT::SIZE, leaves[L]->buffer().data());
                continue;
            }
            if (std::none_of(buf, buf + LeafT::SIZE, [](float v) { return v > 0.0f; })) continue;
            auto* leaf = new LeafT(origin, 0.0f, false);
            std::copy(buf, buf + LeafT::SIZE, leaf->buffer().data());  // values <= 0 are 0: the background
            activatePositive(*leaf);
            leaves[L] = leaf;
        }
    });
    throwIfStopped();
    // 5. Pass 2 (reads pass 1's values only): the settled rows of every leaf with kernels.
    std::vector<std::uint64_t> skip(leafCount, 0);
    if (std::isfinite(o.skipSettledAbove)) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount, 16), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t L = r.begin(); L < r.end(); ++L)
                if (hasKernels[L]) skip[L] = settledRows(bins, L, leaves, tiles, float(o.skipSettledAbove));
        });
    }
    // The constant splats' lists are done with; the kernel splats' now (their leaves are the
    // leaves L with hasKernels[L], in the same ascending order: the k-th is kernelLeaf[k]).
    std::vector<std::uint32_t>().swap(bins.splat);
    std::vector<std::size_t>().swap(bins.start);
    kernelSplats.originsOnly = false;
    const LeafBins kernelBins = binSplatsByLeaf(boxes, leafLo, leafHi, kernelPairs, kernelSplats);
    std::vector<std::uint32_t> kernelBin(leafCount, 0);  // leaf L (hasKernels[L]) -> its kernel bin
    for (std::size_t L = 0, k = 0; L < leafCount; ++L)
        if (hasKernels[L]) {
            assert(k < kernelBins.origin.size() && kernelBins.origin[k] == bins.origin[L]);
            kernelBin[L] = std::uint32_t(k++);
        }
    // 6. Pass 3: the kernel splats, in index order, on the rows not settled; a leaf settled
    //    whole becomes a tile of its centre value (above iso, like the deep-interior tiles).
    //    Each kernel splat's setup is made once (vdb/KernelSetup.h), not once per leaf.
    const KernelSetups setups = kernelSetups(fs, o.voxelSize);
    const AddKernelFn addKernel = selectAddKernel(o.simdRows);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount, 4), [&](const tbb::blocked_range<std::size_t>& r) {
        if (stopping()) return;
        for (std::size_t L = r.begin(); L < r.end(); ++L) {
            if (!hasKernels[L]) continue;
            LeafT* leaf = leaves[L];
            float* buf = leaf->buffer().data();
            if (skip[L] == ~std::uint64_t(0)) {
                tiles[L] = buf[(4 << 6) + (4 << 3) + 4];
                delete leaf;
                leaves[L] = nullptr;
                continue;
            }
            const std::size_t k = kernelBin[L];
            const std::uint32_t* first = kernelBins.splat.data() + kernelBins.start[k];
            const std::uint32_t* last = kernelBins.splat.data() + kernelBins.start[k + 1];
            for (const std::uint32_t* i = first; i != last; ++i)
                addKernel(setups.setup[setups.index[*i]], boxes[*i], bins.origin[L], o.voxelSize, skip[L], buf);
            if (!activatePositive(*leaf)) {
                delete leaf;
                leaves[L] = nullptr;
            }
        }
    });

    throwIfStopped();
    // 7. Insert the leaves in key order (serial: the tree is not thread-safe to grow).
    auto& tree = grid->tree();
    for (std::size_t L = 0; L < leafCount; ++L) {
        if (leaves[L]) tree.addLeaf(leaves[L]);
        else if (tiles[L] > 0.0f) tree.addTile(1, bins.origin[L], tiles[L], true);  // level 1: one leaf's 8^3 voxels
    }
    return grid;
}

RasteriseOptions rasteriseOptions(const ResolvedSettings& s) {
    RasteriseOptions o;
    o.voxelSize = s.voxelSize;
    o.maxVoxels = s.maxVoxels;
    o.memoryLimitBytes = s.memoryLimitBytes;
    o.levelSet = s.buildLevelSet;
    // Wang: leaves deep inside (constant fill only, field well above iso) become tiles.
    if (s.method == SurfaceMethod::Wang && s.wang.interiorTiles) o.interiorTileAbove = 1.5 * s.isoValue;
    // Wang: kernel rows skipped where the fill alone settles the voxels (above iso).
    if (s.method == SurfaceMethod::Wang && s.wang.skipSettled) o.skipSettledAbove = s.isoValue;
    return o;
}

}  // namespace aniso
