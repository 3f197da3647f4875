// The level set's seeds (vdb/SeedBox.h): the closest point on a triangle for the voxels of a box
// in one leaf. The seeds are the closest points (checked against points spread over each
// triangle), and of equal distances the first triangle keeps the voxel, on meshes made of ties:
// vertices on the voxel lattice (exact Voronoi-region boundaries), slivers, degenerate triangles.
#include "vdb/SeedBox.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

using namespace aniso::seeds;

namespace {

using Point = std::array<double, 3>;
using Triangle = std::array<Point, 3>;
constexpr double kBound = 1.0;  // voxels^2: the seed radius of the level set

/// The voxels of the leaf within one voxel of the triangle's bounding box, as MeshLevelSet asks.
SeedBox boxOf(const Triangle& t, const Point& leafOrigin) {
    SeedBox box{{leafOrigin[0], leafOrigin[1], leafOrigin[2]}, {}, {}};
    for (int k = 0; k < 3; ++k) {
        const double lo = std::min({t[0][k], t[1][k], t[2][k]}) - leafOrigin[k];
        const double hi = std::max({t[0][k], t[1][k], t[2][k]}) - leafOrigin[k];
        box.lo[k] = std::max(0, int(std::ceil(lo - 1)));
        box.hi[k] = std::min(kLeafDim - 1, int(std::floor(hi + 1)));
    }
    return box;
}

std::unique_ptr<SeedLeafBest> seedsOf(const std::vector<Triangle>& mesh, const Point& leafOrigin) {
    auto best = std::make_unique<SeedLeafBest>();
    best->reset(kBound);
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Triangle& t = mesh[i];
        const PreparedTriangle p = prepareTriangle(t[0].data(), t[1].data(), t[2].data());
        const SeedBox box = boxOf(t, leafOrigin);
        if (box.lo[0] > box.hi[0] || box.lo[1] > box.hi[1] || box.lo[2] > box.hi[2]) continue;
        seedBox(p, std::uint32_t(i), box, *best);
    }
    return best;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Ties everywhere in the leaf at leafOrigin: triangles with corners on the voxel lattice and
/// its half steps (exact region boundaries and exact equal distances), each repeated with its
/// corners turned and reversed, plus random slivers, needles, points and general triangles.
std::vector<Triangle> tiedMesh(const Point& leafOrigin, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> half(-2, 2 * kLeafDim + 2);  // half voxels
    std::uniform_real_distribution<double> any(-1.0, kLeafDim + 1.0), tiny(-1e-9, 1e-9);
    auto lattice = [&] {
        return Point{leafOrigin[0] + 0.5 * half(rng), leafOrigin[1] + 0.5 * half(rng), leafOrigin[2] + 0.5 * half(rng)};
    };
    auto near = [&](const Point& c, double r) {
        std::uniform_real_distribution<double> d(-r, r);
        return Point{c[0] + d(rng), c[1] + d(rng), c[2] + d(rng)};
    };
    std::vector<Triangle> mesh;
    for (int i = 0; i < 60; ++i) {
        const Point a = lattice();
        const Point b = near(a, 2.5), c = near(a, 2.5);
        Triangle t{a, Point{std::round(2 * b[0]) / 2, std::round(2 * b[1]) / 2, std::round(2 * b[2]) / 2},
                   Point{std::round(2 * c[0]) / 2, std::round(2 * c[1]) / 2, std::round(2 * c[2]) / 2}};
        mesh.push_back(t);
        mesh.push_back({t[1], t[2], t[0]});
        mesh.push_back({t[2], t[1], t[0]});
    }
    for (int i = 0; i < 40; ++i) {  // general triangles of 1-3 voxels, and their turns
        const Point a{leafOrigin[0] + any(rng), leafOrigin[1] + any(rng), leafOrigin[2] + any(rng)};
        const Triangle t{a, near(a, 1.5), near(a, 1.5)};
        mesh.push_back(t);
        mesh.push_back({t[1], t[2], t[0]});
    }
    for (int i = 0; i < 20; ++i) {  // slivers, needles, points
        const Point a = lattice(), b = lattice();
        const Point mid{0.5 * (a[0] + b[0]) + tiny(rng), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
        mesh.push_back({a, b, mid});
        mesh.push_back({a, a, b});
        mesh.push_back({a, a, a});
        mesh.push_back({a, b, a});
    }
    return mesh;
}

}  // namespace

// Each triangle twice in a row: the first copy keeps every voxel (a tie: `<`, not `<=`), with
// the bits of the mesh without the copies.
TEST(SeedBox, TheFirstOfEqualTrianglesKeepsTheVoxel) {
    std::size_t reached = 0, interior = 0, edges = 0, corners = 0;  // over all runs
    for (const Point& origin : {Point{0, 0, 0}, Point{-8, 16, 24}, Point{4096, -8192, 1048576}}) {
        for (unsigned seed = 1; seed <= 4; ++seed) {
            const std::vector<Triangle> mesh = tiedMesh(origin, seed);
            std::vector<Triangle> twice;
            for (const Triangle& t : mesh) {
                twice.push_back(t);
                twice.push_back(t);
            }
            const auto once = seedsOf(mesh, origin);
            const auto both = seedsOf(twice, origin);
            for (int o = 0; o < kLeafVoxels; ++o) {
                ASSERT_TRUE(sameBits(once->distanceSquared[o], both->distanceSquared[o])) << "voxel " << o;
                if (!(once->distanceSquared[o] < kBound)) continue;
                ++reached;
                ASSERT_EQ(both->triangle[o], 2 * once->triangle[o]) << "voxel " << o;
                ASSERT_TRUE(sameBits(once->v[o], both->v[o])) << "voxel " << o;
                ASSERT_TRUE(sameBits(once->w[o], both->w[o])) << "voxel " << o;
                ASSERT_EQ(once->interior[o], both->interior[o]) << "voxel " << o;
                const double v = once->v[o], w = once->w[o];
                const bool corner = (v == 0 || v == 1) && (w == 0 || w == 1);
                interior += once->interior[o];
                corners += !once->interior[o] && corner;
                edges += !once->interior[o] && !corner;
            }
        }
    }
    // every kind of region was met
    EXPECT_GT(reached, 3000u);
    EXPECT_GT(interior, 300u);
    EXPECT_GT(edges, 1000u);
    EXPECT_GT(corners, 300u);
}

// The seeds are the closest points: no point spread over any triangle is nearer (up to the
// spacing of the points), the point a + v ab + w ac is at the seed's distance, and voxels left
// unreached have no triangle within the bound.
TEST(SeedBox, SeedsAreTheClosestPoints) {
    const Point origin{16, -8, 40};
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> any(-1.0, kLeafDim + 1.0), step(-2.0, 2.0);
    std::vector<Triangle> mesh;
    for (int i = 0; i < 80; ++i) {
        const Point a{origin[0] + any(rng), origin[1] + any(rng), origin[2] + any(rng)};
        mesh.push_back({a, Point{a[0] + step(rng), a[1] + step(rng), a[2] + step(rng)},
                        Point{a[0] + step(rng), a[1] + step(rng), a[2] + step(rng)}});
    }
    {
        const auto best = seedsOf(mesh, origin);
        std::size_t reached = 0;
        constexpr int kSteps = 64;  // points a + (i ab + j ac) / kSteps
        for (int o = 0; o < kLeafVoxels; ++o) {
            const Point p{origin[0] + o / 64, origin[1] + (o / 8) % 8, origin[2] + o % 8};
            double nearest = 1e300;  // over the spread points of every triangle, squared
            for (const Triangle& t : mesh)
                for (int i = 0; i <= kSteps; ++i)
                    for (int j = 0; i + j <= kSteps; ++j) {
                        double d2 = 0;
                        for (int k = 0; k < 3; ++k) {
                            const double q = t[0][k] + (i * (t[1][k] - t[0][k]) + j * (t[2][k] - t[0][k])) / kSteps;
                            d2 += (p[k] - q) * (p[k] - q);
                        }
                        nearest = std::min(nearest, d2);
                    }
            const double d2 = best->distanceSquared[o];
            if (!(d2 < kBound)) {
                EXPECT_GT(std::sqrt(nearest), std::sqrt(kBound) - 0.1) << "voxel " << o;
                continue;
            }
            ++reached;
            EXPECT_LE(std::sqrt(d2), std::sqrt(nearest) + 1e-12) << "voxel " << o;
            EXPECT_GT(std::sqrt(d2), std::sqrt(nearest) - 0.1) << "voxel " << o;
            const Triangle& t = mesh[best->triangle[o]];
            double c2 = 0;
            for (int k = 0; k < 3; ++k) {
                const double c = t[0][k] + best->v[o] * (t[1][k] - t[0][k]) + best->w[o] * (t[2][k] - t[0][k]);
                c2 += (p[k] - c) * (p[k] - c);
            }
            EXPECT_NEAR(std::sqrt(c2), std::sqrt(d2), 1e-9) << "voxel " << o;
        }
        EXPECT_GT(reached, 200u);
    }
}

namespace {

/// Every field of the two leaves' seeds, bit for bit (unreached voxels: their bound only).
void expectSameSeeds(const SeedLeafBest& a, const SeedLeafBest& b, const char* what) {
    for (int o = 0; o < kLeafVoxels; ++o) {
        ASSERT_TRUE(sameBits(a.distanceSquared[o], b.distanceSquared[o])) << what << ", voxel " << o;
        if (!(a.distanceSquared[o] < kBound)) continue;
        ASSERT_EQ(a.triangle[o], b.triangle[o]) << what << ", voxel " << o;
        ASSERT_TRUE(sameBits(a.v[o], b.v[o])) << what << ", voxel " << o;
        ASSERT_TRUE(sameBits(a.w[o], b.w[o])) << what << ", voxel " << o;
        ASSERT_EQ(a.interior[o], b.interior[o]) << what << ", voxel " << o;
    }
}

std::unique_ptr<SeedLeafBest> seedsWith(SeedBoxFunction f, const std::vector<Triangle>& mesh, const Point& leafOrigin,
                                        const std::vector<SeedBox>& boxes) {
    auto best = std::make_unique<SeedLeafBest>();
    best->reset(kBound);
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Triangle& t = mesh[i];
        f(prepareTriangle(t[0].data(), t[1].data(), t[2].data()), std::uint32_t(i), boxes[i], *best);
    }
    return best;
}

}  // namespace

// The AVX2 version gives the scalar's bits on the tied meshes (lattice corners, slivers,
// degenerate triangles, repeated triangles: the first nearest still wins) and on random boxes
// of every shape (1 to 8 voxels a side, the lanes past a box's end masked off).
TEST(SeedBox, Avx2GivesTheScalarBits) {
    const SeedBoxFunction avx2 = seedBoxAvx2IfRuns();
    if (!avx2) GTEST_SKIP() << "no AVX2 version in this build or on this processor";
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> corner(0, kLeafDim - 1);
    std::size_t reached = 0;
    for (const Point& origin : {Point{0, 0, 0}, Point{-8, 16, 24}, Point{4096, -8192, 1048576}}) {
        for (unsigned seed = 1; seed <= 4; ++seed) {
            std::vector<Triangle> mesh = tiedMesh(origin, seed);
            const std::size_t n = mesh.size();
            for (std::size_t i = 0; i < n; ++i) mesh.push_back(mesh[i]);  // ties with the first copy
            std::vector<SeedBox> asked, random;
            for (const Triangle& t : mesh) {
                SeedBox box = boxOf(t, origin);
                for (int k = 0; k < 3; ++k) box.hi[k] = std::max(box.hi[k], box.lo[k] - 1);  // empty stays empty
                asked.push_back(box);
                SeedBox any{{origin[0], origin[1], origin[2]}, {}, {}};
                for (int k = 0; k < 3; ++k) {
                    const int a = corner(rng), b = corner(rng);
                    any.lo[k] = std::min(a, b);
                    any.hi[k] = std::max(a, b);
                }
                random.push_back(any);
            }
            const auto scalarAsked = seedsWith(&seedBoxScalar, mesh, origin, asked);
            expectSameSeeds(*scalarAsked, *seedsWith(avx2, mesh, origin, asked), "the triangles' boxes");
            expectSameSeeds(*seedsWith(&seedBoxScalar, mesh, origin, random), *seedsWith(avx2, mesh, origin, random),
                            "random boxes");
            for (int o = 0; o < kLeafVoxels; ++o) reached += scalarAsked->distanceSquared[o] < kBound;
        }
    }
    EXPECT_GT(reached, 3000u);
}
