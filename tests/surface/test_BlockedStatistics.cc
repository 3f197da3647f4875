// Stage 1 by cell-blocked traversal (NeighbourSums, CellStencil) against a naive O(N^2)
// reference: the same neighbour counts, the same statistics to 1e-12, for any grid cell size,
// with particles on cell faces and pairs at exactly l; bit-identical for any thread count and
// instruction set.
#include "core/CubicSpline.h"
#include "surface/NeighbourSums.h"
#include "surface/NeighbourhoodStats.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <random>

using namespace aniso;

namespace {

/// The formulas of NeighbourhoodStats.h over all pairs, the neighbour test of the grid.
std::vector<NeighbourhoodStats> naiveStats(const std::vector<Vec3d>& x, const std::vector<double>& v,
                                           const StatsOptions& o) {
    const double l = o.neighbourRadius, h = o.kernelRadius, R = std::max(l, h);
    std::vector<NeighbourhoodStats> out(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
        double sw = 0, colour = 0;
        Vec3d swy = Vec3d::Zero();
        Eigen::Matrix3d swyy = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < x.size(); ++j) {
            const Vec3d y = x[j] - x[i];
            if (!(y.squaredNorm() < R * R)) continue;
            const double d = y.norm();
            if (d < l) {
                const double w = splineShape(d / l);
                sw += w;
                swy += w * y;
                swyy += w * y * y.transpose();
                out[i].neighboursL += j != i;
            }
            if (d < h) {
                colour += v[j] * 8.0 / (kPi * h * h * h) * splineShape(d / h);
                out[i].neighboursH += j != i;
            }
        }
        const Vec3d mean = swy / sw;
        out[i].smoothedCentre = x[i] + o.lambda * mean;
        out[i].colourValue = colour;
        Eigen::Matrix3d cov = swyy / sw - mean * mean.transpose();
        cov = 0.5 * (cov + cov.transpose());
        symmetricEigen(cov, o.eigenSolver, out[i].eigenvalues, out[i].eigenvectors);
    }
    return out;
}

Eigen::Matrix3d covariance(const NeighbourhoodStats& s) {
    return s.eigenvectors * s.eigenvalues.asDiagonal() * s.eigenvectors.transpose();
}

/// A random cloud plus particles snapped onto the faces, edges and corners of cells of `cell`
/// (the grid's origin is the lowest corner of the cloud) and a few pairs at exactly l along an axis.
std::vector<Vec3d> testCloud(std::size_t n, double cell, double l, const Vec3d& offset, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 0.6);
    std::vector<Vec3d> p;
    p.push_back(offset);  // the lowest corner: cells start here
    for (std::size_t i = 1; i < n; ++i) p.push_back(offset + Vec3d(u(rng), u(rng), u(rng)));
    for (int k = 0; k < 300; ++k) {
        Vec3d x = p[std::size_t(k) * 3 + 1] - offset;
        for (int a = 0; a < 3; ++a)
            if (((k % 7) + 1) >> a & 1) x[a] = std::round(x[a] / cell) * cell;
        p.push_back(offset + x);
    }
    for (int k = 0; k < 20; ++k) p.push_back(p[std::size_t(k) * 11 + 2] + Vec3d(0, l, 0));
    return p;
}

void expectNear(const std::vector<NeighbourhoodStats>& got, const std::vector<NeighbourhoodStats>& ref, double l,
                const std::string& what) {
    ASSERT_EQ(got.size(), ref.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
        const NeighbourhoodStats &a = got[i], &b = ref[i];
        ASSERT_EQ(a.neighboursL, b.neighboursL) << what << " particle " << i;
        ASSERT_EQ(a.neighboursH, b.neighboursH) << what << " particle " << i;
        // Relative to s1, and to the rounding of C = E[y y^T] - mean mean^T (entries up to l^2)
        // where s1 is itself rounding noise (a degenerate neighbourhood).
        const double tol = 1e-12 * b.eigenvalues[0] + 1e-15 * l * l;
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.eigenvalues[k], b.eigenvalues[k], tol) << what << " " << i;
        EXPECT_LT((covariance(a) - covariance(b)).norm(), tol) << what << " " << i;
        EXPECT_LT((a.smoothedCentre - b.smoothedCentre).norm(), 1e-12 * l) << what << " " << i;
        EXPECT_NEAR(a.colourValue, b.colourValue, 1e-12 * b.colourValue) << what << " " << i;
    }
}

void expectIdentical(const std::vector<NeighbourhoodStats>& a, const std::vector<NeighbourhoodStats>& b,
                     const std::string& what) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].neighboursL, b[i].neighboursL) << what << " " << i;
        ASSERT_EQ(a[i].neighboursH, b[i].neighboursH) << what << " " << i;
        ASSERT_EQ(a[i].eigenvalues, b[i].eigenvalues) << what << " " << i;
        ASSERT_EQ(a[i].eigenvectors, b[i].eigenvectors) << what << " " << i;
        ASSERT_EQ(a[i].smoothedCentre, b[i].smoothedCentre) << what << " " << i;
        ASSERT_EQ(a[i].colourValue, b[i].colourValue) << what << " " << i;
    }
}

}  // namespace

// Any cell size (the fast one, the classic max(l, h), finer and coarser), h < l and h > l, near
// and far from the origin: the naive reference's neighbours and statistics.
TEST(BlockedStatistics, MatchesNaiveReference) {
    struct Case {
        double l, h, cellOverR;
        Vec3d offset;
    };
    const Case cases[] = {
        {0.08, 0.04, 1 / 1.99, Vec3d(0, 0, 0)},     {0.08, 0.04, 1.0, Vec3d(0, 0, 0)},
        {0.08, 0.04, 0.2, Vec3d(-3, 1e5, 2)},       {0.08, 0.04, 3.0, Vec3d(0, 0, 0)},
        {0.05, 0.09, 1 / 1.99, Vec3d(1e7, 0, -1e7)}, {0.06, 0.06, 0.5, Vec3d(0.5, 0.5, 0.5)},
    };
    for (const Case& c : cases) {
        StatsOptions o;
        o.neighbourRadius = c.l;
        o.kernelRadius = c.h;
        const double cell = c.cellOverR * std::max(c.l, c.h);
        const std::vector<Vec3d> x = testCloud(1500, cell, c.l, c.offset, 5);
        std::vector<double> v(x.size());
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = 1e-6 * (1 + 0.01 * double(i % 13));
        const NeighbourGrid grid(x, cell);
        const std::string what = "l " + std::to_string(c.l) + " h " + std::to_string(c.h) + " cell/R " +
                                 std::to_string(c.cellOverR) + " offset " + std::to_string(c.offset.norm());
        expectNear(computeNeighbourhoodStats(v, grid, o), naiveStats(x, v, o), c.l, what);
    }
}

// Bit-identical for 1 and 2 threads and for every instruction set of the inner loops.
TEST(BlockedStatistics, ThreadCountAndInstructionSetInvariant) {
    StatsOptions o;
    o.neighbourRadius = 0.08;
    o.kernelRadius = 0.04;
    const std::vector<Vec3d> x = testCloud(20000, statsCellSize(o), o.neighbourRadius, Vec3d(1, 2, 3), 8);
    const std::vector<double> v(x.size(), 8e-6);
    const NeighbourGrid grid(x, statsCellSize(o));
    std::vector<NeighbourhoodStats> one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = computeNeighbourhoodStats(v, grid, o);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = computeNeighbourhoodStats(v, grid, o);
    }
    expectIdentical(one, two, "threads");
    std::vector<SumsCode> codes = {SumsCode::Sse2, SumsCode::Scalar};
    if (fastestSumsCode() == SumsCode::Avx2) codes.push_back(SumsCode::Avx2);
    std::printf("[ sums ] fastest instruction set here: %s\n",
                fastestSumsCode() == SumsCode::Avx2 ? "AVX2" : fastestSumsCode() == SumsCode::Sse2 ? "SSE2" : "scalar");
    for (SumsCode code : codes) {
        o.sumsCode = code;
        expectIdentical(computeNeighbourhoodStats(v, grid, o), two, "instruction set " + std::to_string(int(code)));
    }
}

// A crowded cell (more particles than a work item) and coincident particles.
TEST(BlockedStatistics, CrowdedCellsAndDuplicates) {
    StatsOptions o;
    o.neighbourRadius = 0.2;
    o.kernelRadius = 0.1;
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(0.0, 0.05);
    std::vector<Vec3d> x;
    for (int i = 0; i < 700; ++i) x.emplace_back(u(rng), u(rng), u(rng));
    for (int i = 0; i < 100; ++i) x.push_back(x[std::size_t(i)]);
    for (int i = 0; i < 50; ++i) x.emplace_back(0.5, 0.5, 0.5);
    const std::vector<double> v(x.size(), 1e-6);
    const NeighbourGrid grid(x, statsCellSize(o));
    expectNear(computeNeighbourhoodStats(v, grid, o), naiveStats(x, v, o), o.neighbourRadius, "crowded");
}

// sqrt(d2) < r <=> d2 < sqrtLimit(r), on both sides of the limit.
TEST(BlockedStatistics, SqrtLimitIsExact) {
    for (double r : {0.08, 0.04, 1.0, 2.0, 1e-5 * 8, 1e3 * 8, 0.1, 1.0 / 3.0}) {
        const double t = sqrtLimit(r);
        EXPECT_GE(std::sqrt(t), r);
        EXPECT_LT(std::sqrt(std::nextafter(t, 0.0)), r);
    }
}
