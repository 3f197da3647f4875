#include "sph/NeighbourLists.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>

namespace aniso::sph {

namespace {
constexpr std::size_t kChunk = 256;
}  // namespace

bool StaticBoundaryRegion::contains(const Vec3d& x) const {
    const Box& c = container;
    if ((x.array() < c.min.array() + reach).any() || (x.array() > c.max.array() - reach).any()) return true;
    for (const Box& b : obstacles)
        if ((x.array() > b.min.array() - reach).all() && (x.array() < b.max.array() + reach).all()) return true;
    return false;
}

void buildNeighbourLists(const std::vector<Vec3d>& x, const NeighbourGrid& fluidGrid,
                         const NeighbourGrid& staticGrid, std::uint32_t staticCount,
                         const StaticBoundaryRegion& region, const NeighbourGrid* rigidGrid,
                         std::size_t rigidCount, double reach, NeighbourLists& lists) {
    const std::size_t n = x.size();
    const std::size_t nChunks = (n + kChunk - 1) / kChunk;
    auto& fOff = lists.fluidOffset;
    auto& bOff = lists.boundaryOffset;
    lists.chunkFluid.resize(nChunks);
    lists.chunkBoundary.resize(nChunks);
    fOff.assign(n + 1, 0);
    bOff.assign(n + 1, 0);
    const bool rigid = rigidGrid && rigidCount > 0;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nChunks, 1), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t c = rg.begin(); c < rg.end(); ++c) {
            auto& fb = lists.chunkFluid[c];
            auto& bb = lists.chunkBoundary[c];
            fb.clear();
            bb.clear();
            for (std::size_t i = c * kChunk, e = std::min(n, (c + 1) * kChunk); i < e; ++i) {
                const std::size_t f0 = fb.size(), b0 = bb.size();
                const Vec3d xi = x[i];
                fluidGrid.forEachWithin(xi, reach, [&](std::uint32_t j, const Vec3d&) {
                    if (j != i) fb.push_back(j);
                });
                if (region.contains(xi))
                    staticGrid.forEachWithin(xi, reach, [&](std::uint32_t j, const Vec3d&) { bb.push_back(j); });
                if (rigid)
                    rigidGrid->forEachWithin(xi, reach, [&](std::uint32_t j, const Vec3d&) { bb.push_back(staticCount + j); });
                fOff[i + 1] = std::uint32_t(fb.size() - f0);
                bOff[i + 1] = std::uint32_t(bb.size() - b0);
            }
        }
    });
    for (std::size_t i = 0; i < n; ++i) {
        fOff[i + 1] += fOff[i];
        bOff[i + 1] += bOff[i];
    }
    lists.fluid.resize(fOff[n]);
    lists.boundary.resize(bOff[n]);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nChunks, 1), [&](const tbb::blocked_range<std::size_t>& rg) {
        for (std::size_t c = rg.begin(); c < rg.end(); ++c) {
            std::copy(lists.chunkFluid[c].begin(), lists.chunkFluid[c].end(), lists.fluid.begin() + fOff[c * kChunk]);
            std::copy(lists.chunkBoundary[c].begin(), lists.chunkBoundary[c].end(), lists.boundary.begin() + bOff[c * kChunk]);
        }
    });
    // Transposed lists rigid particle -> fluid particles (in fluid order: deterministic).
    if (!rigid) return;
    auto& rOff = lists.rigidOffset;
    rOff.assign(rigidCount + 1, 0);
    for (std::uint32_t b : lists.boundary)
        if (b >= staticCount) ++rOff[b - staticCount + 1];
    for (std::size_t k = 0; k < rigidCount; ++k) rOff[k + 1] += rOff[k];
    lists.rigidFluid.resize(rOff[rigidCount]);
    std::vector<std::uint32_t> fill(rOff.begin(), rOff.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
        for (std::uint32_t s = bOff[i]; s < bOff[i + 1]; ++s)
            if (lists.boundary[s] >= staticCount) lists.rigidFluid[fill[lists.boundary[s] - staticCount]++] = std::uint32_t(i);
}

}  // namespace aniso::sph
