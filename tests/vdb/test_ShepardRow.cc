// The velocity lattice's row kernel (vdb/ShepardRow.h): the SSE2 version gives the bits of the
// scalar one, and both the bits of the plain definition W += P(d / h), S += P(d / h) v, visiting
// exactly the nodes of the row within h.
#include "core/CubicSpline.h"
#include "vdb/ShepardRow.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

using namespace aniso;
using namespace aniso::velocity;

namespace {

struct Sums {
    alignas(16) double w[8] = {};
    alignas(16) double s[3][8] = {};
    RowSums view() { return RowSums{w, {s[0], s[1], s[2]}}; }
};

bool sameBits(const Sums& a, const Sums& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(VelocityRow, VersionsAndDefinitionAgreeBitForBit) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> place(-6.0, 14.0), off(0.0, 30.0), vel(-3.0, 3.0);
    std::uniform_int_distribution<unsigned> mask(0, 255);
    for (const double hn : {4.0, 3.7, 2.0, 1.3}) {
        std::size_t inside = 0;
        for (int trial = 0; trial < 4000; ++trial) {
            Sums scalar, fast, plain;
            const int particles = 1 + trial % 5;  // several particles in turn: the sums' order
            for (int k = 0; k < particles; ++k) {
                const double v[3] = {vel(rng), vel(rng), trial % 7 ? vel(rng) : -0.0};
                const RowParticle p{place(rng), trial % 3 ? off(rng) * hn * hn / 30.0 : 0.0, hn, hn * hn, 1.0 / hn,
                                    hasExactInverse(hn), v};
                const unsigned row = mask(rng);
                addShepardRowScalar(p, row, scalar.view());
                addShepardRow(p, row, fast.view());
                for (int z = 0; z < 8; ++z) {  // the definition, as the lattice had it node by node
                    const double d2 = p.dxy2 + (z - p.uz) * (z - p.uz);
                    if (!((row >> z) & 1u) || !(d2 < p.hn2)) continue;
                    const double w = splineShape(std::sqrt(d2) / hn);
                    plain.w[z] += w;
                    for (int a = 0; a < 3; ++a) plain.s[a][z] += w * v[a];
                    inside += w > 0;
                }
            }
            ASSERT_TRUE(sameBits(scalar, fast)) << "hn " << hn << " trial " << trial;
            ASSERT_TRUE(sameBits(scalar, plain)) << "hn " << hn << " trial " << trial;
        }
        EXPECT_GT(inside, 2000u) << hn;  // the rows do meet the kernels
    }
}

TEST(VelocityRow, ExactInverseOnlyForPowersOfTwo) {
    EXPECT_TRUE(hasExactInverse(4.0));
    EXPECT_TRUE(hasExactInverse(0.25));
    EXPECT_FALSE(hasExactInverse(3.0));
    EXPECT_FALSE(hasExactInverse(0.0));
    EXPECT_FALSE(hasExactInverse(INFINITY));
}
