// Fixed-radius neighbour search on a sparse uniform grid.
//
// Particles are bucketed into cubic cells of side `cellSize` and sorted by cell key (z, then y,
// then x), so the cells of one row along x are one contiguous run. A query of radius <= cellSize
// scans the 3 x 3 rows around the query's cell (3 cells each); a larger radius scans
// +-ceil(radius / cellSize) cells along each axis. A row costs one binary search. Only occupied
// cells are stored, so memory follows the particles, never their bounding box. Cell coordinates
// are taken relative to the lowest particle, so a scene far from the origin behaves like one at it.
// The cells themselves (key, sorted particle run) are exposed for cell-by-cell traversals
// (core/CellStencil.h).
//
// Determinism: a query visits neighbours in a fixed order (by cell, then by particle index), so
// sums over neighbours do not depend on the thread count.
#pragma once

#include "core/ParticleFrame.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace aniso {

class NeighbourGrid {
public:
    NeighbourGrid() = default;
    /// Builds the grid (parallel). Throws std::invalid_argument for a non-positive cell size,
    /// non-finite positions or an extent of more than 2^21 cells along an axis. When
    /// `fallbackCellSize` > cellSize is given, an extent too wide for `cellSize` uses cells of
    /// `fallbackCellSize` instead (and throws only if that is too wide as well).
    NeighbourGrid(const std::vector<Vec3d>& positions, double cellSize, double fallbackCellSize = 0);
    /// Builds the grid on a given lattice: cell (i, j, k) spans origin + [i, i + 1) cellSize ...
    /// (no fallback). Tiles of a frame (vdb/TiledSurface.h) use the lattice of the whole frame, so
    /// that a particle's neighbours come in the same order as in the untiled frame. Throws
    /// std::invalid_argument as above, and for a particle below `origin` along some axis.
    NeighbourGrid(const std::vector<Vec3d>& positions, double cellSize, const Vec3d& origin);

    /// The lowest corner of cell (0, 0, 0), world units (the lowest particle for the first constructor).
    const Vec3d& origin() const { return mOrigin; }

    double cellSize() const { return mCellSize; }
    std::size_t size() const { return mSortedIndex.size(); }
    std::size_t occupiedCells() const { return mCellKey.size(); }

    /// Calls `fn(j, xj)` for every particle j with |x_j - p| < radius (strictly), any radius >= 0
    /// (cheapest for radius <= cellSize()). `p` need not be a particle; a particle at p itself is
    /// included.
    template <class Fn>
    void forEachWithin(const Vec3d& p, double radius, Fn&& fn) const;

    /// Particle indices in cell order: a cache-friendly processing order.
    const std::vector<std::uint32_t>& cellOrder() const { return mSortedIndex; }
    /// Positions in cell order: sortedPositions()[s] is the position of particle cellOrder()[s].
    const std::vector<Vec3d>& sortedPositions() const { return mSortedPosition; }

    // --- cells, for cell-by-cell traversals -------------------------------------------------
    struct Cell {
        std::int64_t i, j, k;        ///< cell coordinates, 0 .. 2^21 - 1
        std::uint32_t begin, end;    ///< its particles: cellOrder()[begin .. end)
    };
    /// Occupied cell `c` (0 <= c < occupiedCells()), in ascending key order.
    Cell cell(std::size_t c) const {
        const std::uint64_t m = (std::uint64_t(1) << kBits) - 1, key = mCellKey[c];
        return {std::int64_t(key & m), std::int64_t((key >> kBits) & m), std::int64_t(key >> (2 * kBits)),
                mCellStart[c], mCellStart[c + 1]};
    }
    /// The particles of cells i0..i1 of row (j, k), as one run cellOrder()[begin .. end); the
    /// coordinates are clipped to the grid (an empty run when the row lies outside). With a
    /// `hint`, the search for the first cell starts there (galloping), which must be at or before
    /// it: a hint from a run of a smaller (i0, j, k) key; it is updated to this run's first cell.
    std::pair<std::uint32_t, std::uint32_t> rowRun(std::int64_t i0, std::int64_t i1, std::int64_t j, std::int64_t k,
                                                   std::size_t* hint = nullptr) const;

private:
    static constexpr int kBits = 21;
    static constexpr std::int64_t kMaxCell = (std::int64_t(1) << kBits) - 1;

    std::uint64_t key(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return (std::uint64_t(k) << (2 * kBits)) | (std::uint64_t(j) << kBits) | std::uint64_t(i);
    }
    /// Index of the first cell whose key is >= `key`, searching from cell `from` on.
    std::size_t lowerCell(std::uint64_t key, std::size_t from = 0) const;
    /// Steps 2 and 3 of the constructors: keys on the lattice (mOrigin, mCellSize), sort, cells.
    void bucket(const std::vector<Vec3d>& positions);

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
    // Cells to scan on each side: 1 while radius <= cellSize (a sphere from inside the centre
    // cell reaches only its neighbours), else ceil(radius / cellSize).
    const std::int64_t reach = radius <= mCellSize ? 1 : std::int64_t(std::ceil(radius / mCellSize));
    const Vec3d c = (p - mOrigin) / mCellSize;
    const std::int64_t ci = static_cast<std::int64_t>(std::floor(c.x()));
    const std::int64_t cj = static_cast<std::int64_t>(std::floor(c.y()));
    const std::int64_t ck = static_cast<std::int64_t>(std::floor(c.z()));
    for (std::int64_t k = ck - reach; k <= ck + reach; ++k) {
        for (std::int64_t j = cj - reach; j <= cj + reach; ++j) {
            const auto [a, b] = rowRun(ci - reach, ci + reach, j, k);
            for (std::uint32_t s = a; s < b; ++s) {
                const Vec3d& x = mSortedPosition[s];
                if ((x - p).squaredNorm() < r2) fn(mSortedIndex[s], x);
            }
        }
    }
}

inline std::pair<std::uint32_t, std::uint32_t> NeighbourGrid::rowRun(std::int64_t i0, std::int64_t i1, std::int64_t j,
                                                                     std::int64_t k, std::size_t* hint) const {
    i0 = std::max<std::int64_t>(i0, 0);
    i1 = std::min<std::int64_t>(i1, kMaxCell);
    if (i0 > i1 || j < 0 || j > kMaxCell || k < 0 || k > kMaxCell) return {0, 0};
    const std::size_t a = lowerCell(key(i0, j, k), hint ? *hint : 0);
    if (hint) *hint = a;
    std::size_t b = a;  // a row spans a few cells: scan instead of a second binary search
    const std::uint64_t last = key(i1, j, k);
    while (b < mCellKey.size() && mCellKey[b] <= last) ++b;
    return {mCellStart[a], mCellStart[b]};
}

}  // namespace aniso
