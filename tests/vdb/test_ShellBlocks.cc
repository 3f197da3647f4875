// shellLeaves (vdb/ShellBlocks): the padded per-leaf vector distance transform gives every voxel
// the closest point and the leaves a brute-force Jacobi transform over the whole set gives, for
// 1 to 3 shells, far from the origin, and the same for any thread count.
#include "vdb/ShellBlocks.h"

#include "core/Errors.h"

#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <vector>

using namespace aniso;
using openvdb::Coord;
using openvdb::Vec3d;
using openvdb::Vec3s;

namespace {

using Points = std::map<Coord, Vec3s>;  // voxel (global) -> closest point (local coordinates)

/// Seeds scattered on a slanted sheet across leaf borders: voxel -> a point within 1 voxel.
Points randomSeeds(const Coord& origin, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    Points seeds;
    for (int x = -12; x < 20; ++x)
        for (int y = -12; y < 20; ++y) {
            const int z = (x + 2 * y) / 5 + (rng() % 2);
            if (rng() % 5 == 0) continue;  // holes
            const Coord g = origin.offsetBy(x, y, z);
            seeds[g] = Vec3s(float(x + u(rng)), float(y + u(rng)), float(z + u(rng)));
        }
    return seeds;
}

std::vector<std::unique_ptr<SeedLeaf>> seedLeaves(const Points& seeds) {
    std::map<Coord, std::unique_ptr<SeedLeaf>> byLeaf;
    for (const auto& [g, q] : seeds) {
        const Coord o((g.x() >> 3) * 8, (g.y() >> 3) * 8, (g.z() >> 3) * 8);
        auto& leaf = byLeaf[o];
        if (!leaf) {
            leaf = std::make_unique<SeedLeaf>();
            leaf->origin = o;
        }
        const auto offset = openvdb::FloatTree::LeafNodeType::coordToOffset(g);
        leaf->append(offset, q, 0.5f);  // (the map's order is ascending offsets within a leaf)
    }
    std::vector<std::unique_ptr<SeedLeaf>> out;
    for (auto& [o, leaf] : byLeaf) out.push_back(std::move(leaf));
    return out;
}

/// Seeds on a slanted sheet whose closest points sit on a half-voxel lattice (exact in float),
/// so many voxels see two neighbours' points at exactly the same distance, and every `nudge`-th
/// point moved by one float ulp, so others see distances a rounding step apart.
Points tiedSeeds(const Coord& origin, unsigned seed, int nudge) {
    std::mt19937 rng(seed);
    Points seeds;
    int n = 0;
    for (int x = -12; x < 20; ++x)
        for (int y = -12; y < 20; ++y) {
            const int z = (x + y) / 3;
            if (rng() % 4 == 0) continue;
            Vec3s q(float(x + 0.5 * int(rng() % 3) - 0.5), float(y + 0.5 * int(rng() % 3) - 0.5),
                    float(z + 0.5 * int(rng() % 3) - 0.5));
            const int axis = int(rng() % 3);
            if (++n % nudge == 0) q[axis] = std::nextafter(q[axis], 1e9f);
            seeds[origin.offsetBy(x, y, z)] = q;
        }
    return seeds;
}

Coord leafOf(const Coord& g) { return Coord((g.x() >> 3) * 8, (g.y() >> 3) * 8, (g.z() >> 3) * 8); }

struct Expected {
    Points reached;
    std::set<Coord> leaves;
};

/// The definition, voxel by voxel over the whole set: shell k gives each voxel not reached the
/// nearest (strictly below reachSquared, first in dx, dy, dz order) of its neighbours' points;
/// the leaves are the seeds' leaves and those the 26-neighbourhoods of shells 0 .. n - 1 meet.
/// `ties` (if given) counts the voxels whose nearest distance two neighbours' points share.
Expected reference(const Points& seeds, int shells, double reachSquared, const Coord& origin, int* ties = nullptr) {
    Expected e;
    e.reached = seeds;
    Points frontier = seeds;
    for (const auto& [g, q] : seeds) e.leaves.insert(leafOf(g));
    for (int k = 1; k <= shells; ++k) {
        std::set<Coord> candidates;
        for (const auto& [g, q] : frontier)
            for (int dx = -1; dx <= 1; ++dx)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dz = -1; dz <= 1; ++dz) {
                        candidates.insert(g.offsetBy(dx, dy, dz));
                        e.leaves.insert(leafOf(g.offsetBy(dx, dy, dz)));
                    }
        Points found;
        for (const Coord& c : candidates) {
            if (e.reached.count(c)) continue;
            const Vec3d p(c.x() - origin.x(), c.y() - origin.y(), c.z() - origin.z());
            double best = reachSquared;
            for (int dx = -1; dx <= 1; ++dx)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dz = -1; dz <= 1; ++dz) {
                        const auto it = e.reached.find(c.offsetBy(dx, dy, dz));
                        if (it == e.reached.end()) continue;
                        const double d2 = (p - Vec3d(it->second)).lengthSqr();
                        if (ties && d2 == best) ++*ties;
                        if (d2 < best) {
                            best = d2;
                            found[c] = it->second;
                        }
                    }
        }
        for (const auto& f : found) e.reached.insert(f);
        frontier = found;
    }
    return e;
}

Expected blocks(const Points& seeds, int shells, double reachSquared, const Coord& origin) {
    Expected e;
    std::mutex m;
    const auto leaves = shellLeaves(seedLeaves(seeds), shells, reachSquared, origin,
                                    [&](const Coord& o, const ShellLeafValues& v) {
                                        std::lock_guard<std::mutex> lock(m);
                                        e.leaves.insert(o);
                                        for (auto it = v.reached.beginOn(); it; ++it)
                                            e.reached[o + openvdb::FloatTree::LeafNodeType::offsetToLocalCoord(it.pos())] =
                                                v.closest[it.pos()];
                                        return std::make_unique<openvdb::FloatTree::LeafNodeType>(o, 0.0f);
                                    });
    EXPECT_EQ(leaves.size(), e.leaves.size());
    return e;
}

}  // namespace

TEST(ShellBlocks, MatchTheWholeSetTransformVoxelForVoxel) {
    for (const Coord origin : {Coord(0, 0, 0), Coord(800003, -400005, 240001)})
        for (int shells = 1; shells <= 3; ++shells) {
            const Points seeds = randomSeeds(origin, unsigned(shells));
            const double reach = (shells + 1.0) * (shells + 1.0);
            const Expected want = reference(seeds, shells, reach, origin);
            const Expected got = blocks(seeds, shells, reach, origin);
            EXPECT_GT(want.reached.size(), 2 * seeds.size());
            EXPECT_EQ(got.leaves, want.leaves) << shells << " shells";
            ASSERT_EQ(got.reached.size(), want.reached.size()) << shells << " shells";
            for (const auto& [g, q] : want.reached) {
                const auto it = got.reached.find(g);
                ASSERT_NE(it, got.reached.end()) << g;
                EXPECT_EQ(it->second, q) << g << " " << shells << " shells";
            }
        }
}

TEST(ShellBlocks, SameForAnyThreadCount) {
    const Points seeds = randomSeeds(Coord(-37, 5, 91), 9);
    Expected one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = blocks(seeds, 2, 9.0, Coord(-37, 5, 91));
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = blocks(seeds, 2, 9.0, Coord(-37, 5, 91));
    }
    EXPECT_EQ(one.leaves, two.leaves);
    EXPECT_EQ(one.reached, two.reached);
}

TEST(ShellBlocks, NearTiesResolveAsTheSequentialDoubleScan) {
    // Equal and one-ulp-apart distances: the nearest is the first in dx, dy, dz order of those
    // strictly nearest in double, near and far from the origin, for 1 and 2 threads.
    for (const Coord origin : {Coord(0, 0, 0), Coord(-900007, 300001, 700003)})
        for (int shells = 1; shells <= 3; ++shells) {
            const Points seeds = tiedSeeds(origin, unsigned(10 + shells), 3);
            const double reach = (shells + 1.0) * (shells + 1.0);
            int ties = 0;
            const Expected want = reference(seeds, shells, reach, origin, &ties);
            EXPECT_GT(ties, 100) << "the sheet must produce ties";
            for (const int threads : {1, 2}) {
                tbb::global_control c(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
                const Expected got = blocks(seeds, shells, reach, origin);
                EXPECT_EQ(got.leaves, want.leaves);
                ASSERT_EQ(got.reached.size(), want.reached.size());
                int differing = 0;
                for (const auto& [g, q] : want.reached) differing += got.reached.count(g) && got.reached.at(g) == q ? 0 : 1;
                EXPECT_EQ(differing, 0) << shells << " shells, " << threads << " threads, origin " << origin;
            }
        }
}

/// Squared distance of q to p in float as the SIMD prefilter computes it ((x^2 + y^2) + z^2).
float floatDistanceSquared(const Vec3s& p, const Vec3s& q) {
    const float ex = p.x() - q.x(), ey = p.y() - q.y(), ez = p.z() - q.z();
    return (ex * ex + ey * ey) + ez * ez;
}

TEST(ShellBlocks, FloatOrderThatDiffersFromTheDoubleOneResolvesInDouble) {
    // Two seeds on either side of an empty voxel c (local (0, 0, 0)): A (first in dx, dy, dz
    // order) and B, whose point is A's with x and y swapped and moved by a few float ulps so
    // that it is nearer to c in double but farther in float (roundings of the squares). c
    // must take B's point, as the double scan gives; a float scan, or a prefilter without a
    // margin, would take A's.
    const Vec3s zero(0.0f, 0.0f, 0.0f);
    const auto ulps = [](float v, int n) {
        for (int s = 0; s < std::abs(n); ++s) v = std::nextafter(v, n > 0 ? 10.0f : -10.0f);
        return v;
    };
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-0.9f, 0.9f);
    Vec3s a, b;
    bool found = false;
    for (int n = 0; n < 100000 && !found; ++n) {
        const Vec3s q(u(rng), u(rng), u(rng));
        for (int i = -2; i <= 2 && !found; ++i)
            for (int j = -2; j <= 2 && !found; ++j) {
                const Vec3s r(ulps(q.y(), i), ulps(q.x(), j), q.z());
                if (Vec3d(r).lengthSqr() < Vec3d(q).lengthSqr() &&
                    floatDistanceSquared(zero, r) > floatDistanceSquared(zero, q)) {
                    a = q;
                    b = r;
                    found = true;
                }
            }
    }
    ASSERT_TRUE(found) << "no float/double order inversion constructed";
    for (const Coord origin : {Coord(0, 0, 0), Coord(800003, -400005, 240001)})
        for (int shells = 1; shells <= 2; ++shells) {
            const Points seeds = {{origin.offsetBy(-1, 0, 0), a}, {origin.offsetBy(1, 0, 0), b}};
            const double reach = (shells + 1.0) * (shells + 1.0);
            const Expected want = reference(seeds, shells, reach, origin);
            ASSERT_EQ(want.reached.at(origin), b);
            const Expected got = blocks(seeds, shells, reach, origin);
            ASSERT_TRUE(got.reached.count(origin));
            EXPECT_EQ(got.reached.at(origin), b) << shells << " shells, origin " << origin;
            EXPECT_EQ(got.reached, want.reached);
            EXPECT_EQ(got.leaves, want.leaves);
        }
}

TEST(ShellBlocks, MoreShellsThanABlockRowHoldsIsAUsageError) {
    // A block row is one 64-bit word: 8 + 2 shells <= 64 voxels.
    const Points seeds = {{Coord(3, 4, 5), Vec3s(3.2f, 4.1f, 5.3f)}, {Coord(8, 4, 5), Vec3s(8.4f, 4.0f, 5.0f)}};
    EXPECT_NO_THROW(blocks(seeds, 28, 29.0 * 29.0, Coord(0, 0, 0)));
    EXPECT_THROW(shellLeaves(seedLeaves(seeds), 29, 30.0 * 30.0, Coord(0, 0, 0),
                             [](const Coord& o, const ShellLeafValues&) {
                                 return std::make_unique<openvdb::FloatTree::LeafNodeType>(o, 0.0f);
                             }),
                 UsageError);
}
