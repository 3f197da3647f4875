#include "core/NeighbourGrid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace aniso {

namespace {
struct Box {
    Vec3d lo = Vec3d::Constant(INFINITY), hi = Vec3d::Constant(-INFINITY);
    bool finite = true;
};

/// The bounds of the positions; throws for a non-finite one or more than 2^32 particles.
Box particleBox(const std::vector<Vec3d>& positions, double cellSize) {
    if (!(cellSize > 0) || !std::isfinite(cellSize))
        throw std::invalid_argument("NeighbourGrid: cell size must be positive, got " + std::to_string(cellSize));
    const std::size_t n = positions.size();
    if (n > std::size_t(0xffffffffu)) throw std::invalid_argument("NeighbourGrid: more than 2^32 particles");
    const Box box = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 4096), Box(),
        [&](const tbb::blocked_range<std::size_t>& r, Box b) {
            for (std::size_t i = r.begin(); i < r.end(); ++i) {
                b.finite = b.finite && positions[i].allFinite();
                b.lo = b.lo.cwiseMin(positions[i]);
                b.hi = b.hi.cwiseMax(positions[i]);
            }
            return b;
        },
        [](const Box& a, const Box& b) {
            return Box{a.lo.cwiseMin(b.lo), a.hi.cwiseMax(b.hi), a.finite && b.finite};
        });
    if (!box.finite) throw std::invalid_argument("NeighbourGrid: non-finite particle position");
    return box;
}

void checkSpan(double extent, double cellSize, double maxCell) {
    if (extent / cellSize >= maxCell)
        throw std::invalid_argument("NeighbourGrid: particles span more than 2^21 cells of size " +
                                    std::to_string(cellSize) + " along an axis");
}
}  // namespace

NeighbourGrid::NeighbourGrid(const std::vector<Vec3d>& positions, double cellSize, double fallbackCellSize)
    : mCellSize(cellSize) {
    // 1. Bounds (the lowest corner becomes the origin of cell coordinates).
    const Box box = particleBox(positions, cellSize);
    if (positions.empty()) { mCellStart.push_back(0); return; }
    mOrigin = box.lo;
    const double extent = (box.hi - box.lo).maxCoeff();
    if (extent / cellSize >= double(kMaxCell) && std::isfinite(fallbackCellSize) && fallbackCellSize > cellSize)
        cellSize = mCellSize = fallbackCellSize;
    checkSpan(extent, cellSize, double(kMaxCell));
    bucket(positions);
}

NeighbourGrid::NeighbourGrid(const std::vector<Vec3d>& positions, double cellSize, const Vec3d& origin)
    : mCellSize(cellSize), mOrigin(origin) {
    const Box box = particleBox(positions, cellSize);
    if (positions.empty()) { mCellStart.push_back(0); return; }
    if ((box.lo - origin).minCoeff() < 0)
        throw std::invalid_argument("NeighbourGrid: a particle lies below the lattice origin");
    checkSpan((box.hi - origin).maxCoeff(), cellSize, double(kMaxCell));
    bucket(positions);
}

void NeighbourGrid::bucket(const std::vector<Vec3d>& positions) {
    const std::size_t n = positions.size();
    const double cellSize = mCellSize;
    // 2. Cell key of every particle, then sort by (key, index): a total order, so the result
    //    does not depend on the thread count.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
            const Vec3d c = (positions[i] - mOrigin) / cellSize;
            keyed[i] = {key(std::int64_t(c.x()), std::int64_t(c.y()), std::int64_t(c.z())), std::uint32_t(i)};
        }
    });
    tbb::parallel_sort(keyed.begin(), keyed.end());

    // 3. Occupied cells and particle runs.
    mSortedIndex.resize(n);
    mSortedPosition.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t s = r.begin(); s < r.end(); ++s) {
            mSortedIndex[s] = keyed[s].second;
            mSortedPosition[s] = positions[keyed[s].second];
        }
    });
    for (std::size_t s = 0; s < n; ++s) {
        if (s == 0 || keyed[s].first != keyed[s - 1].first) {
            mCellKey.push_back(keyed[s].first);
            mCellStart.push_back(std::uint32_t(s));
        }
    }
    mCellStart.push_back(std::uint32_t(n));
}

std::size_t NeighbourGrid::lowerCell(std::uint64_t k, std::size_t from) const {
    const auto begin = mCellKey.begin();
    if (from == 0) return std::size_t(std::lower_bound(begin, mCellKey.end(), k) - begin);
    // Galloping: steps of 1, 2, 4, ... from `from`, then a binary search in the last step.
    const std::size_t n = mCellKey.size();
    std::size_t lo = from, step = 1;
    if (lo >= n || mCellKey[lo] >= k) return lo;
    while (lo + step < n && mCellKey[lo + step] < k) {
        lo += step;
        step *= 2;
    }
    const std::size_t hi = std::min(n, lo + step);
    return std::size_t(std::lower_bound(begin + std::ptrdiff_t(lo) + 1, begin + std::ptrdiff_t(hi), k) - begin);
}

}  // namespace aniso
