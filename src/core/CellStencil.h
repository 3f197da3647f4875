// The cells around a cell that can hold neighbours of any of its particles: the stencil of a
// cell-blocked traversal. Gathered once, the stencil's particles are the candidates of every
// particle of the centre cell, so the rows are looked up once per cell instead of per particle.
//
// Cell (ci+di, cj+dj, ck+dk) is in the stencil of cell (ci, cj, ck) when the gap between the two
// boxes, g_a = max(0, |d_a| - 1) cells along axis a, satisfies
//     (g_x^2 + g_y^2 + g_z^2) cellSize^2 <= radius^2 (1 + 1e-6)
// (boxes closer than the radius; the margin keeps boxes that touch the sphere exactly, since
// rounding decides into which of two cells a particle on their common face falls). Per row
// (dj, dk) that is a run di = -w .. w, one binary search (NeighbourGrid::rowRun).
//
// Runs come in a fixed order (dk, then dj ascending; within a run by cell, then particle index),
// so a sum over the candidates in that order does not depend on the thread count.
#pragma once

#include "core/NeighbourGrid.h"

#include <cstdint>
#include <vector>

namespace aniso {

class CellStencil {
public:
    /// The stencil for neighbours closer than `radius` on cells of side `cellSize`.
    CellStencil(double cellSize, double radius);

    /// Where the rows of the last cell were found: for cells visited in ascending order, each
    /// row's search starts from the last (NeighbourGrid::rowRun's hint). One per thread.
    struct Cursor {
        std::size_t lastCell = std::size_t(-1);
        std::vector<std::size_t> rowCell;
    };

    /// Calls `fn(begin, end)` for each non-empty run grid.cellOrder()[begin .. end) of the
    /// stencil of `grid.cell(c)`. `grid` must have cells of the size this stencil was made for.
    template <class Fn>
    void forEachRun(const NeighbourGrid& grid, std::size_t c, Cursor& cursor, Fn&& fn) const {
        // Rows are translated with the cell, so their first cells only move forward while c grows.
        if (cursor.lastCell == std::size_t(-1) || c <= cursor.lastCell) cursor.rowCell.assign(mRows.size(), 0);
        cursor.lastCell = c;
        const NeighbourGrid::Cell centre = grid.cell(c);
        for (std::size_t q = 0; q < mRows.size(); ++q) {
            const Row& r = mRows[q];
            const auto [a, b] = grid.rowRun(centre.i - r.halfWidth, centre.i + r.halfWidth, centre.j + r.dj,
                                            centre.k + r.dk, &cursor.rowCell[q]);
            if (a < b) fn(a, b);
        }
    }

    /// Number of cells in the stencil (for tests and tuning).
    std::size_t cellCount() const;

private:
    struct Row {
        std::int64_t dj, dk, halfWidth;
    };
    std::vector<Row> mRows;  ///< by dk, then dj
};

}  // namespace aniso
