// Stage 1: neighbourhood statistics are invariant under translation and thread count.
#include "surface/NeighbourhoodStats.h"
#include "support/Lattice.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

using namespace aniso;

namespace {
std::vector<NeighbourhoodStats> statsOf(const ParticleFrame& f, double r) {
    StatsOptions o;
    o.kernelRadius = 4 * r;
    o.neighbourRadius = 8 * r;
    NeighbourGrid grid(f.position, o.neighbourRadius);
    return computeNeighbourhoodStats(std::vector<double>(f.size(), 8 * r * r * r), grid, o);
}
}  // namespace

TEST(Statistics, InteriorOfLatticeIsIsotropicAndFull) {
    const double r = 0.25;  // binary-exact lattice: a neighbour at exactly h is excluded (strict <)
    const ParticleFrame f = shapes::paperSphere(r);
    ASSERT_EQ(f.size(), 925u);
    const auto st = statsOf(f, r);
    // The centre particle (at the origin) has a symmetric neighbourhood.
    for (std::size_t i = 0; i < f.size(); ++i) {
        if (f.position[i].norm() > 1e-12) continue;
        EXPECT_NEAR(st[i].eigenvalues[0] / st[i].eigenvalues[2], 1.0, 1e-9);
        EXPECT_LT((st[i].smoothedCentre - f.position[i]).norm(), 1e-12);
        // Lattice points closer than 2 spacings (h = 4r), excluding itself: 6 + 12 + 8.
        EXPECT_EQ(st[i].neighboursH, 26);
        EXPECT_NEAR(st[i].colourValue, 1.0, 0.05);  // sum V W_iso ~ 1 inside a full lattice
    }
}

TEST(Statistics, TranslationInvariant) {
    const double r = 0.25;  // binary-exact lattice and shift: neighbours at exactly l stay excluded
    const ParticleFrame a = shapes::paperCube(r), b = shapes::paperCube(r, Vec3d(1e5, -1e5, 3e4));
    const auto sa = statsOf(a, r), sb = statsOf(b, r);
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(sa[i].neighboursL, sb[i].neighboursL);
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(sa[i].eigenvalues[k], sb[i].eigenvalues[k], 1e-9 * sa[i].eigenvalues[0]);
        EXPECT_NEAR(((sb[i].smoothedCentre - b.position[i]) - (sa[i].smoothedCentre - a.position[i])).norm(), 0.0, 1e-9);
    }
}

TEST(Statistics, ThreadCountInvariant) {
    const double r = 0.025;
    const ParticleFrame f = shapes::paperSphere(r);
    std::vector<NeighbourhoodStats> one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = statsOf(f, r);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = statsOf(f, r);
    }
    for (std::size_t i = 0; i < f.size(); ++i) {
        EXPECT_EQ(one[i].eigenvalues, two[i].eigenvalues);
        EXPECT_EQ(one[i].smoothedCentre, two[i].smoothedCentre);
        EXPECT_EQ(one[i].colourValue, two[i].colourValue);
    }
}

TEST(Statistics, EigenSolversAgreeOnWellSeparatedSpectra) {
    Eigen::Matrix3d c;
    c << 3, 0.5, 0.1, 0.5, 2, 0.2, 0.1, 0.2, 1;
    Eigen::Vector3d va, vb;
    Eigen::Matrix3d ra, rb;
    symmetricEigen(c, EigenSolver::Iterative, va, ra);
    symmetricEigen(c, EigenSolver::Direct, vb, rb);
    EXPECT_TRUE(va.isApprox(vb, 1e-10));
    EXPECT_GE(va[0], va[1]);
    EXPECT_GE(va[1], va[2]);
    EXPECT_TRUE((ra * va.asDiagonal() * ra.transpose()).isApprox(c, 1e-12));
}
