// The simulator's Verlet lists (sph/NeighbourLists.h) alone, against an all-pairs search: every
// pair within reach and no other, static neighbours only inside the static region, and the
// transposed rigid lists; the same lists for 1 and 2 threads.
#include "sph/NeighbourLists.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <random>

using namespace aniso;
using namespace aniso::sph;

namespace {

std::vector<Vec3d> randomPoints(std::mt19937& rng, std::size_t n, const Vec3d& lo, const Vec3d& hi) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3d> p(n);
    for (Vec3d& x : p) x = lo + Vec3d(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo);
    return p;
}

/// The indices of `points` within `reach` of x (strictly: as NeighbourGrid::forEachWithin), ascending.
std::vector<std::uint32_t> within(const std::vector<Vec3d>& points, const Vec3d& x, double reach, std::uint32_t add,
                                  std::size_t skip = SIZE_MAX) {
    std::vector<std::uint32_t> out;
    for (std::size_t j = 0; j < points.size(); ++j)
        if (j != skip && (points[j] - x).squaredNorm() <= reach * reach) out.push_back(std::uint32_t(j) + add);
    return out;
}

std::vector<std::uint32_t> sorted(std::vector<std::uint32_t> v) {
    std::sort(v.begin(), v.end());
    return v;
}

}  // namespace

TEST(NeighbourLists, MatchAllPairsSearch) {
    std::mt19937 rng(7);
    const double reach = 0.1;
    const std::vector<Vec3d> fluid = randomPoints(rng, 1500, Vec3d(0, 0, 0), Vec3d(1, 0.6, 0.5));
    const std::vector<Vec3d> walls = randomPoints(rng, 600, Vec3d(-0.05, -0.05, -0.05), Vec3d(1.05, 0.65, 0.55));
    const std::vector<Vec3d> rigid = randomPoints(rng, 200, Vec3d(0.4, 0.2, 0.2), Vec3d(0.6, 0.4, 0.3));
    StaticBoundaryRegion region;
    region.container = Box{Vec3d(0, 0, 0), Vec3d(1, 0.6, 0.5)};
    region.obstacles = {Box{Vec3d(0.7, 0.1, 0.1), Vec3d(0.8, 0.2, 0.2)}};
    region.reach = reach;
    const NeighbourGrid fluidGrid(fluid, reach), staticGrid(walls, reach), rigidGrid(rigid, reach);
    const std::uint32_t nStatic = std::uint32_t(walls.size());
    NeighbourLists lists[2];
    for (int threads : {1, 2}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        buildNeighbourLists(fluid, fluidGrid, staticGrid, nStatic, region, &rigidGrid, rigid.size(), reach,
                            lists[threads - 1]);
    }
    EXPECT_EQ(lists[0].fluid, lists[1].fluid);
    EXPECT_EQ(lists[0].boundary, lists[1].boundary);
    EXPECT_EQ(lists[0].rigidFluid, lists[1].rigidFluid);
    const NeighbourLists& l = lists[1];
    ASSERT_EQ(l.fluidOffset.size(), fluid.size() + 1);
    std::size_t staticQueries = 0, rigidPairs = 0;
    std::vector<std::vector<std::uint32_t>> rigidWant(rigid.size());
    for (std::size_t i = 0; i < fluid.size(); ++i) {
        const std::vector<std::uint32_t> got(l.fluid.begin() + l.fluidOffset[i], l.fluid.begin() + l.fluidOffset[i + 1]);
        ASSERT_EQ(sorted(got), within(fluid, fluid[i], reach, 0, i)) << "fluid " << i;
        std::vector<std::uint32_t> want;
        if (region.contains(fluid[i])) {
            want = within(walls, fluid[i], reach, 0);
            ++staticQueries;
        }
        const std::vector<std::uint32_t> r = within(rigid, fluid[i], reach, nStatic);
        for (std::uint32_t b : r) rigidWant[b - nStatic].push_back(std::uint32_t(i));
        rigidPairs += r.size();
        want.insert(want.end(), r.begin(), r.end());
        const std::vector<std::uint32_t> gotB(l.boundary.begin() + l.boundaryOffset[i],
                                              l.boundary.begin() + l.boundaryOffset[i + 1]);
        ASSERT_EQ(sorted(gotB), want) << "fluid " << i;
    }
    EXPECT_GT(staticQueries, 100u);
    EXPECT_LT(staticQueries, fluid.size());  // the middle of the tank asks no wall
    EXPECT_GT(rigidPairs, 100u);
    for (std::size_t k = 0; k < rigid.size(); ++k) {
        const std::vector<std::uint32_t> got(l.rigidFluid.begin() + l.rigidOffset[k],
                                             l.rigidFluid.begin() + l.rigidOffset[k + 1]);
        ASSERT_EQ(got, rigidWant[k]) << "rigid " << k;  // ascending fluid order
    }
}
