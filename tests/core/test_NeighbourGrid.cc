#include "core/NeighbourGrid.h"

#include <gtest/gtest.h>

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
    for (const Vec3d offset : {Vec3d(0, 0, 0), Vec3d(-3.5, 1e5, 7)}) {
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
