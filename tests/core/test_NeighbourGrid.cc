#include "core/CellStencil.h"
#include "core/NeighbourGrid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

using namespace aniso;

namespace {
std::vector<Vec3d> randomCloud(std::size_t n, double extent, Vec3d offset, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, extent);
    std::vector<Vec3d> p(n);
    for (auto& x : p) x = offset + Vec3d(u(rng), u(rng), u(rng));
    return p;
}
}  // namespace

// The grid finds exactly the particles a brute-force scan finds.
TEST(NeighbourGrid, MatchesBruteForce) {
    for (const Vec3d& offset : {Vec3d(0, 0, 0), Vec3d(-3.5, 1e5, 7)}) {
        const auto p = randomCloud(3000, 1.0, offset, 7);
        const double radius = 0.08;
        NeighbourGrid grid(p, radius);
        for (std::size_t i = 0; i < p.size(); i += 37) {
            std::set<std::uint32_t> found, expected;
            grid.forEachWithin(p[i], radius, [&](std::uint32_t j, const Vec3d& xj) {
                EXPECT_EQ(xj, p[j]);
                found.insert(j);
            });
            for (std::size_t j = 0; j < p.size(); ++j)
                if ((p[j] - p[i]).squaredNorm() < radius * radius) expected.insert(std::uint32_t(j));
            EXPECT_EQ(found, expected) << "particle " << i;
        }
    }
}

// Two clusters far apart occupy only the cells they touch (memory follows the particles).
TEST(NeighbourGrid, SparseCells) {
    auto a = randomCloud(500, 0.1, Vec3d(0, 0, 0), 1);
    const auto b = randomCloud(500, 0.1, Vec3d(1000, 1000, 1000), 2);
    a.insert(a.end(), b.begin(), b.end());
    NeighbourGrid grid(a, 0.05);
    EXPECT_LE(grid.occupiedCells(), 2u * 27u);
    EXPECT_EQ(grid.size(), 1000u);
}

TEST(NeighbourGrid, RejectsBadInput) {
    EXPECT_THROW(NeighbourGrid({Vec3d(0, 0, 0)}, 0.0), std::invalid_argument);
    EXPECT_THROW(NeighbourGrid({Vec3d(0, 0, 0), Vec3d(NAN, 0, 0)}, 1.0), std::invalid_argument);
    EXPECT_THROW(NeighbourGrid({Vec3d(0, 0, 0), Vec3d(1e9, 0, 0)}, 1e-3), std::invalid_argument);
    NeighbourGrid empty(std::vector<Vec3d>{}, 1.0);
    int calls = 0;
    empty.forEachWithin(Vec3d(0, 0, 0), 1.0, [&](std::uint32_t, const Vec3d&) { ++calls; });
    EXPECT_EQ(calls, 0);
}

// A radius larger than the cell scans +-ceil(radius / cellSize) cells: still exactly brute force.
TEST(NeighbourGrid, RadiusLargerThanCell) {
    const auto p = randomCloud(2000, 1.0, Vec3d(2.0, -1.0, 1e5), 3);
    for (const double cell : {0.08 / 1.99, 0.08 / 3.0, 0.03}) {
        NeighbourGrid grid(p, cell);
        const double radius = 0.08;
        for (std::size_t i = 0; i < p.size(); i += 29) {
            std::set<std::uint32_t> found, expected;
            grid.forEachWithin(p[i], radius, [&](std::uint32_t j, const Vec3d&) { found.insert(j); });
            for (std::size_t j = 0; j < p.size(); ++j)
                if ((p[j] - p[i]).squaredNorm() < radius * radius) expected.insert(std::uint32_t(j));
            EXPECT_EQ(found, expected) << "cell " << cell << " particle " << i;
        }
    }
}

// Too wide for 2^21 cells of the preferred size: the fallback cell is used, else it throws.
TEST(NeighbourGrid, FallbackCellSizeForWideScenes) {
    const std::vector<Vec3d> p = {Vec3d(0, 0, 0), Vec3d(3000, 0, 0)};
    EXPECT_THROW(NeighbourGrid(p, 1e-3), std::invalid_argument);
    const NeighbourGrid grid(p, 1e-3, 2e-3);
    EXPECT_EQ(grid.cellSize(), 2e-3);
    EXPECT_EQ(NeighbourGrid(p, 1e-2, 2e-2).cellSize(), 1e-2);  // fits: the preferred cell
    EXPECT_THROW(NeighbourGrid(p, 1e-4, 1e-3), std::invalid_argument);
}

// The stencil of a cell holds every particle closer than the radius to any particle of the cell,
// for radii of less than one up to several cells, particles on cell faces included.
TEST(CellStencil, HoldsEveryNeighbourOfTheCell) {
    auto p = randomCloud(1500, 1.0, Vec3d(-0.5, 7.0, 1e5), 9);
    const double radius = 0.08;
    for (const double cells : {0.7, 1.0, 1.99, 2.0, 2.5, 4.3}) {
        const double cell = radius / cells;
        auto q = p;
        // Particles exactly on cell faces, edges and corners (the origin is the lowest particle).
        Vec3d lo = p[0];
        for (const Vec3d& x : p) lo = lo.cwiseMin(x);
        for (int k = 0; k < 200; ++k) {
            Vec3d x = q[std::size_t(k) * 7];
            for (int a = 0; a < 3; ++a)
                if ((k >> a) & 1) x[a] = lo[a] + std::round((x[a] - lo[a]) / cell) * cell;
            q.push_back(x);
        }
        const NeighbourGrid grid(q, cell);
        const CellStencil stencil(cell, radius);
        CellStencil::Cursor cursor;
        const auto& order = grid.cellOrder();
        for (std::size_t c = 0; c < grid.occupiedCells(); c += 3) {
            std::set<std::uint32_t> candidates;
            stencil.forEachRun(grid, c, cursor, [&](std::uint32_t a, std::uint32_t b) {
                for (std::uint32_t s = a; s < b; ++s) candidates.insert(order[s]);
            });
            const NeighbourGrid::Cell cc = grid.cell(c);
            for (std::uint32_t s = cc.begin; s < cc.end; ++s)
                for (std::size_t j = 0; j < q.size(); ++j) {
                    if ((q[j] - q[order[s]]).squaredNorm() < radius * radius) {
                        EXPECT_TRUE(candidates.count(std::uint32_t(j))) << cells << " cells, particle " << order[s];
                    }
                }
        }
    }
}

// Row searches from a hint (galloping) find what a full binary search finds.
TEST(CellStencil, CursorMatchesFreshSearch) {
    const auto p = randomCloud(4000, 1.0, Vec3d(0, 0, 0), 4);
    const NeighbourGrid grid(p, 0.04);
    const CellStencil stencil(0.04, 0.0796);
    CellStencil::Cursor cursor;
    for (std::size_t c = 0; c < grid.occupiedCells(); ++c) {
        std::vector<std::pair<std::uint32_t, std::uint32_t>> a, b;
        CellStencil::Cursor fresh;
        stencil.forEachRun(grid, c, cursor, [&](std::uint32_t x, std::uint32_t y) { a.emplace_back(x, y); });
        stencil.forEachRun(grid, c, fresh, [&](std::uint32_t x, std::uint32_t y) { b.emplace_back(x, y); });
        ASSERT_EQ(a, b) << "cell " << c;
    }
    EXPECT_EQ(stencil.cellCount(), 125u);  // just under 2 cells of radius: the 5 x 5 x 5 block
}

// On a given lattice (a tile of a frame): a subset of the particles, in the same relative order,
// visits each particle's neighbours in the order the whole set's grid visits them.
TEST(NeighbourGrid, GivenLatticeKeepsTheOrderOfASubset) {
    const auto p = randomCloud(3000, 1.0, Vec3d(0.3, -0.2, 0.1), 7);
    const NeighbourGrid whole(p, 0.05);
    std::vector<Vec3d> sub;
    std::vector<std::uint32_t> index;  // sub -> p
    for (std::uint32_t i = 0; i < p.size(); ++i)
        if (p[i].x() > 0.5) sub.push_back(p[i]), index.push_back(i);
    const NeighbourGrid tile(sub, whole.cellSize(), whole.origin());
    const NeighbourGrid own(sub, whole.cellSize());  // its own lattice (its lowest particle)
    bool ownDiffers = false;
    for (std::uint32_t s = 0; s < sub.size(); ++s) {
        if (sub[s].x() < 0.5 + 0.1) continue;  // every neighbour within 0.1 is in the subset
        std::vector<std::uint32_t> a, b, c;
        whole.forEachWithin(sub[s], 0.1, [&](std::uint32_t j, const Vec3d&) { a.push_back(j); });
        tile.forEachWithin(sub[s], 0.1, [&](std::uint32_t j, const Vec3d&) { b.push_back(index[j]); });
        own.forEachWithin(sub[s], 0.1, [&](std::uint32_t j, const Vec3d&) { c.push_back(index[j]); });
        ASSERT_EQ(a, b) << "particle " << index[s];
        ownDiffers = ownDiffers || a != c;
    }
    EXPECT_TRUE(ownDiffers) << "the subset's own lattice happened to be the whole set's: the test shows nothing";
    EXPECT_THROW(NeighbourGrid(p, 0.05, whole.origin() + Vec3d(0.01, 0, 0)), std::invalid_argument);  // below it
}
