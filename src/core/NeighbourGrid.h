// Fixed-radius neighbour search on a sparse uniform grid.
//
// Particles are bucketed into cubic cells of side `cellSize` (at least the largest query radius)
// and sorted by cell key (z, then y, then x), so the three cells of one row along x are one
// contiguous run: a query does 9 binary searches and scans 9 runs. Only occupied cells are
// stored, so memory follows the particles, never their bounding box. Cell coordinates are taken
// relative to the lowest particle, so a scene far from the origin behaves like one at it.
//
// Determinism: a query visits neighbours in a fixed order (by cell, then by particle index), so
// sums over neighbours do not depend on the thread count.
#pragma once

#include "core/ParticleFrame.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace aniso {

class NeighbourGrid {
public:
    NeighbourGrid() = default;
    /// Builds the grid (parallel). Throws std::invalid_argument for a non-positive cell size,
    /// non-finite positions or an extent of more than 2^21 cells along an axis.
    NeighbourGrid(const std::vector<Vec3d>& positions, double cellSize);

    double cellSize() const { return mCellSize; }
    std::size_t size() const { return mSortedIndex.size(); }
    std::size_t occupiedCells() const { return mCellKey.size(); }

    /// Calls `fn(j, xj)` for every particle j with |x_j - p| < radius (strictly), where
    /// radius <= cellSize(). `p` need not be a particle; a particle at p itself is included.
    template <class Fn>
    void forEachWithin(const Vec3d& p, double radius, Fn&& fn) const;

    /// Particle indices in cell order: a cache-friendly processing order.
    const std::vector<std::uint32_t>& cellOrder() const { return mSortedIndex; }

private:
    static constexpr int kBits = 21;
    static constexpr std::int64_t kMaxCell = (std::int64_t(1) << kBits) - 1;

    std::uint64_t key(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return (std::uint64_t(k) << (2 * kBits)) | (std::uint64_t(j) << kBits) | std::uint64_t(i);
    }
    /// Index of the first cell whose key is >= `key`.
    std::size_t lowerCell(std::uint64_t key) const;

    double mCellSize = 0;
    Vec3d mOrigin = Vec3d::Zero();
    std::vector<std::uint64_t> mCellKey;      ///< occupied cells, ascending
    std::vector<std::uint32_t> mCellStart;    ///< first sorted particle of each cell (+ end)
    std::vector<std::uint32_t> mSortedIndex;  ///< particle index, in cell order
    std::vector<Vec3d> mSortedPosition;       ///< positions in cell order
};

template <class Fn>
void NeighbourGrid::forEachWithin(const Vec3d& p, double radius, Fn&& fn) const {
    if (mCellKey.empty()) return;
    const double r2 = radius * radius;
    const Vec3d c = (p - mOrigin) / mCellSize;
    const std::int64_t ci = static_cast<std::int64_t>(std::floor(c.x()));
    const std::int64_t cj = static_cast<std::int64_t>(std::floor(c.y()));
    const std::int64_t ck = static_cast<std::int64_t>(std::floor(c.z()));
    const std::int64_t i0 = std::max<std::int64_t>(ci - 1, 0), i1 = std::min<std::int64_t>(ci + 1, kMaxCell);
    if (i0 > i1) return;
    for (std::int64_t k = std::max<std::int64_t>(ck - 1, 0); k <= std::min<std::int64_t>(ck + 1, kMaxCell); ++k) {
        for (std::int64_t j = std::max<std::int64_t>(cj - 1, 0); j <= std::min<std::int64_t>(cj + 1, kMaxCell); ++j) {
            const std::size_t a = lowerCell(key(i0, j, k));
            const std::size_t b = lowerCell(key(i1, j, k) + 1);
            for (std::uint32_t s = mCellStart[a], e = mCellStart[b]; s < e; ++s) {
                const Vec3d& x = mSortedPosition[s];
                if ((x - p).squaredNorm() < r2) fn(mSortedIndex[s], x);
            }
        }
    }
}

}  // namespace aniso
