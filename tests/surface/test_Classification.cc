// Stage 3 on the paper's test shapes (Wang et al. 2016, figures 3 and 4): every boundary
// particle of the 925-particle sphere and the 1000-particle cube comes out near-surface.
#include "surface/Classification.h"
#include "support/Lattice.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace aniso;

namespace {
struct Counts {
    int boundary = 0, boundaryNear = 0, interior = 0, interiorNear = 0;
};

Counts classify(const ParticleFrame& f, double r, double l) {
    StatsOptions o;
    o.kernelRadius = 4 * r;
    o.neighbourRadius = l;
    NeighbourGrid grid(f.position, std::max(o.neighbourRadius, o.kernelRadius));
    const auto st = computeNeighbourhoodStats(std::vector<double>(f.size(), 8 * r * r * r), grid, o);
    const auto near = classifyParticles(st, 1.1, 25);
    const auto boundary = shapes::latticeBoundary(f, 2 * r);
    Counts c;
    for (std::size_t i = 0; i < f.size(); ++i) {
        if (boundary[i]) { ++c.boundary; c.boundaryNear += near[i]; }
        else { ++c.interior; c.interiorNear += near[i]; }
    }
    return c;
}

void check(const char* shape, const ParticleFrame& f, double r, double l) {
    const Counts c = classify(f, r, l);
    EXPECT_EQ(c.boundaryNear, c.boundary) << shape;
    std::printf("[ classification ] %s, l = %.0fr: %d/%d boundary near-surface, %d/%d interior near-surface\n",
                shape, l / r, c.boundaryNear, c.boundary, c.interiorNear, c.interior);
    ::testing::Test::RecordProperty(std::string(shape) + "_interior_near_surface", c.interiorNear);
}
}  // namespace

TEST(Classification, PaperSphereBoundaryIsNearSurface) {
    const double r = 0.025;
    const ParticleFrame f = shapes::paperSphere(r);
    ASSERT_EQ(f.size(), 925u);
    check("sphere925", f, r, 8 * r);
    check("sphere925", f, r, 4 * r);
}

TEST(Classification, PaperCubeBoundaryIsNearSurface) {
    const double r = 0.025;
    const ParticleFrame f = shapes::paperCube(r);
    ASSERT_EQ(f.size(), 1000u);
    check("cube1000", f, r, 8 * r);
    check("cube1000", f, r, 4 * r);
}

TEST(Classification, RatioAndRules) {
    NeighbourhoodStats st;
    st.neighboursL = 100;
    st.neighboursH = 30;
    st.eigenvalues = Eigen::Vector3d(1.0, 1.0, 1.0);
    EXPECT_DOUBLE_EQ(eigenvalueRatio(st), 1.0);
    EXPECT_FALSE(isNearSurface(st, 1.1, 25));
    st.eigenvalues[2] = 0.5;
    EXPECT_TRUE(isNearSurface(st, 1.1, 25));
    st.eigenvalues[2] = 0.0;
    EXPECT_TRUE(std::isinf(eigenvalueRatio(st)));
    st.eigenvalues[2] = 1.0;
    st.neighboursL = 10;  // few neighbours
    EXPECT_TRUE(isNearSurface(st, 1.1, 25));
}
