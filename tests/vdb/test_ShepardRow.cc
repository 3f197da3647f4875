// The velocity lattice's row kernel (vdb/ShepardRow.h): the SSE2 version gives the bits of the
// scalar one, and both the bits of the plain definition W += P(d / h), S += P(d / h) v, visiting
// exactly the nodes of the row within h; over a leaf of rows, the AVX2 version (on a processor
// that has it) the bits of both.
#include "core/CpuFeatures.h"
#include "core/CubicSpline.h"
#include "vdb/ShepardRow.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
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

namespace {

struct Leaf {
    alignas(32) double w[512] = {};
    alignas(32) double s[3][512] = {};
    LeafSums view() { return LeafSums{w, {s[0], s[1], s[2]}}; }
};

bool sameBits(const Leaf& a, const Leaf& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(VelocityRow, LeafVersionsAgreeBitForBitWithTheDefinition) {
    std::mt19937_64 rng(29);
    std::uniform_real_distribution<double> place(-5.0, 12.0), vel(-3.0, 3.0);
    const bool avx2 =
#if defined(ANISO_HAVE_AVX2_SHEPARD)
        cpuRunsAvx2();
#else
        false;
#endif
    for (const double hn : {4.0, 3.7, 2.0, 1.3}) {
        std::size_t inside = 0;
        for (int trial = 0; trial < 300; ++trial) {
            std::uint64_t words[8];  // sparse, dense and empty rows
            for (auto& word : words) word = trial % 4 == 0 ? ~std::uint64_t(0) : rng() & rng() & (trial % 3 ? rng() : ~std::uint64_t(0));
            Leaf scalar, sse2, fast, plain;
            for (int k = 0; k < 1 + trial % 6; ++k) {  // several particles in turn: the sums' order
                const double v[3] = {vel(rng), vel(rng), trial % 7 ? vel(rng) : -0.0};
                LeafParticle p{{place(rng), place(rng), place(rng)}, {0, 0}, {7, 7}, 0xffu, hn, hn * hn, 1.0 / hn,
                               hasExactInverse(hn), v};
                for (int a = 0; a < 2; ++a) {  // rows within reach, as the lattice bounds them
                    p.lo[a] = std::max(0, int(std::ceil(p.u[a] - hn)));
                    p.hi[a] = std::min(7, int(std::floor(p.u[a] + hn)));
                }
                const int zlo = std::max(0, int(std::ceil(p.u[2] - hn))), zhi = std::min(7, int(std::floor(p.u[2] + hn)));
                if (zlo > zhi || p.lo[0] > p.hi[0] || p.lo[1] > p.hi[1]) continue;
                p.zRange = ((2u << zhi) - 1u) & ~((1u << zlo) - 1u);
                addShepardParticleScalar(p, words, scalar.view());
                addShepardParticle(p, words, sse2.view());
#if defined(ANISO_HAVE_AVX2_SHEPARD)
                if (avx2) addShepardParticleAvx2(p, words, fast.view());
#endif
                for (int n = 0; n < 512; ++n) {  // the definition, node by node
                    const int x = n >> 6, y = (n >> 3) & 7, z = n & 7;
                    if (!((words[x] >> (n & 63)) & 1u)) continue;
                    const double d2 = ((x - p.u[0]) * (x - p.u[0]) + (y - p.u[1]) * (y - p.u[1])) + (z - p.u[2]) * (z - p.u[2]);
                    if (!(d2 < p.hn2)) continue;
                    const double w = splineShape(std::sqrt(d2) / hn);
                    plain.w[n] += w;
                    for (int a = 0; a < 3; ++a) plain.s[a][n] += w * v[a];
                    inside += w > 0;
                }
            }
            ASSERT_TRUE(sameBits(scalar, plain)) << "hn " << hn << " trial " << trial;
            ASSERT_TRUE(sameBits(scalar, sse2)) << "hn " << hn << " trial " << trial;
            if (avx2) {
                ASSERT_TRUE(sameBits(scalar, fast)) << "hn " << hn << " trial " << trial;
            }
        }
        EXPECT_GT(inside, 300u) << hn;  // the rows do meet the kernels
    }
    if (!avx2) GTEST_SKIP() << "no AVX2 here: the AVX2 version is not compared";
}

TEST(VelocityRow, ExactInverseOnlyForPowersOfTwo) {
    EXPECT_TRUE(hasExactInverse(4.0));
    EXPECT_TRUE(hasExactInverse(0.25));
    EXPECT_FALSE(hasExactInverse(3.0));
    EXPECT_FALSE(hasExactInverse(0.0));
    EXPECT_FALSE(hasExactInverse(INFINITY));
}
