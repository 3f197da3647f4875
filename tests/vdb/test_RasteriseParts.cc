// The rasteriser's parts alone (vdb/LeafBins.h, vdb/SplatRows.h, vdb/InteriorLeaves.h), each
// against a brute-force reference: the bins against a map of leaves, the rows against the kernel
// evaluated voxel by voxel, the erosion against the 27-neighbour test.
#include "core/CubicSpline.h"
#include "vdb/InteriorLeaves.h"
#include "vdb/LeafBins.h"
#include "vdb/SplatRows.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <map>
#include <random>
#include <tuple>

using namespace aniso;
using namespace aniso::raster;

namespace {

using LeafKey = std::tuple<int, int, int>;

/// Random boxes: `n` in a cube of `span` voxels at `offset`, each up to `size` voxels wide.
std::vector<IndexBox> randomBoxes(std::mt19937& rng, int n, int span, int size, std::int64_t offset) {
    std::uniform_int_distribution<int> at(-span / 2, span / 2), width(0, size);
    std::vector<IndexBox> boxes(n);
    for (IndexBox& b : boxes)
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = offset + at(rng);
            b.hi[a] = b.lo[a] + width(rng);
        }
    return boxes;
}

/// binSplatsByLeaf's inputs (leaf range, pair count) and the brute-force bins it must equal.
LeafBins binsOf(const std::vector<IndexBox>& boxes, std::map<LeafKey, std::vector<std::uint32_t>>& reference) {
    std::int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
    double pairs = 0;
    for (std::size_t i = 0; i < boxes.size(); ++i) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], leafOf(boxes[i].lo[a]));
            hi[a] = std::max(hi[a], leafOf(boxes[i].hi[a]));
        }
        pairs += leavesOf(boxes[i]);
        for (std::int64_t x = boxes[i].lo[0]; x <= boxes[i].hi[0]; ++x)
            for (std::int64_t y = boxes[i].lo[1]; y <= boxes[i].hi[1]; ++y)
                for (std::int64_t z = boxes[i].lo[2]; z <= boxes[i].hi[2]; ++z) {
                    auto& bin = reference[LeafKey(int(leafOf(x) * 8), int(leafOf(y) * 8), int(leafOf(z) * 8))];
                    if (bin.empty() || bin.back() != i) bin.push_back(std::uint32_t(i));
                }
    }
    return binSplatsByLeaf(boxes, lo, hi, std::size_t(pairs));
}

void expectBinsEqual(const LeafBins& bins, const std::map<LeafKey, std::vector<std::uint32_t>>& reference) {
    ASSERT_EQ(bins.origin.size(), reference.size());
    ASSERT_EQ(bins.start.size(), reference.size() + 1);
    std::size_t L = 0;
    for (const auto& [key, splats] : reference) {  // std::map: ascending (x, y, z), the bins' order
        const auto [x, y, z] = key;
        ASSERT_EQ(bins.origin[L], openvdb::Coord(x, y, z)) << "leaf " << L;
        const std::vector<std::uint32_t> got(bins.splat.begin() + bins.start[L], bins.splat.begin() + bins.start[L + 1]);
        ASSERT_EQ(got, splats) << "leaf " << L;
        ++L;
    }
}

/// A kernel splat at `centre` (world) with a random rotation and axes of 1.5 to 4 voxels.
Splat randomKernelSplat(std::mt19937& rng, const Vec3d& centre, double voxel) {
    std::uniform_real_distribution<double> axis(1.5, 4.0);
    const Eigen::Matrix3d rot = Eigen::Quaterniond(Eigen::Vector4d::Random().normalized()).toRotationMatrix();
    const Eigen::Vector3d radii(axis(rng) * voxel, axis(rng) * voxel, axis(rng) * voxel);
    const Eigen::Matrix3d g = radii.cwiseInverse().asDiagonal() * rot.transpose();  // |G r| < 1 inside
    const Eigen::Matrix3d ginv = g.inverse();
    Splat s;
    s.centre = centre;
    s.g = g.cast<float>();
    for (int a = 0; a < 3; ++a) s.halfExtent[a] = float(ginv.row(a).norm());  // the ellipsoid's extent
    s.amplitude = 0.7f;
    return s;
}

}  // namespace

TEST(LeafBins, CountingSortMatchesBruteForce) {
    std::mt19937 rng(3);
    const std::vector<IndexBox> boxes = randomBoxes(rng, 3000, 120, 20, -37);  // dense: counting sort
    std::map<LeafKey, std::vector<std::uint32_t>> reference;
    const LeafBins bins = binsOf(boxes, reference);
    expectBinsEqual(bins, reference);
}

TEST(LeafBins, SparseSortMatchesBruteForceAndThreadCount) {
    std::mt19937 rng(4);
    // Two droplets 2^20 voxels apart: the box between them exceeds the counting sort's budget.
    std::vector<IndexBox> boxes = randomBoxes(rng, 500, 40, 12, 0);
    const std::vector<IndexBox> far = randomBoxes(rng, 500, 40, 12, std::int64_t(1) << 20);
    boxes.insert(boxes.end(), far.begin(), far.end());
    std::map<LeafKey, std::vector<std::uint32_t>> reference;
    LeafBins bins[2];
    for (int threads : {1, 2}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        reference.clear();
        bins[threads - 1] = binsOf(boxes, reference);
    }
    expectBinsEqual(bins[0], reference);
    expectBinsEqual(bins[1], reference);
}

TEST(LeafBins, ASubsetIsBinnedAsItsSplatsAloneAndAddLeavesGivesTheUnion) {
    // The rasteriser bins its constant splats and its kernel splats apart (vdb/RasteriseField.cc):
    // each subset's bins must be those of its splats alone (indices into the whole frame), in the
    // dense (counting sort) and the sparse (sort) cases, and the union of the two leaf sets the
    // leaves of all splats, with no splat added to a leaf of the other kind only.
    for (const bool sparse : {false, true}) {
        std::mt19937 rng(sparse ? 6 : 5);
        std::vector<IndexBox> boxes = randomBoxes(rng, 2000, 100, 16, -11);
        if (sparse) {
            const std::vector<IndexBox> far = randomBoxes(rng, 300, 40, 12, std::int64_t(1) << 20);
            boxes.insert(boxes.end(), far.begin(), far.end());
        }
        std::vector<std::uint8_t> kind(boxes.size());
        for (auto& k : kind) k = std::uint8_t(rng() % 3 == 0);  // a third "kernels"
        std::map<LeafKey, std::vector<std::uint32_t>> all;
        binsOf(boxes, all);
        std::int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
        double pairs[2] = {0, 0};
        for (std::size_t i = 0; i < boxes.size(); ++i) {
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], leafOf(boxes[i].lo[a]));
                hi[a] = std::max(hi[a], leafOf(boxes[i].hi[a]));
            }
            pairs[kind[i]] += leavesOf(boxes[i]);
        }
        std::map<LeafKey, std::vector<std::uint32_t>> of[2];  // the bins of each kind, from all's
        for (const auto& [key, splats] : all)
            for (const std::uint32_t i : splats) of[kind[i]][key].push_back(i);
        LeafBins bins[2];
        for (std::uint8_t k : {0, 1}) {
            bins[k] = binSplatsByLeaf(boxes, lo, hi, std::size_t(pairs[k]), SplatSubset{kind.data(), k, false});
            expectBinsEqual(bins[k], of[k]);
            const LeafBins origins = binSplatsByLeaf(boxes, lo, hi, std::size_t(pairs[k]), SplatSubset{kind.data(), k, true});
            EXPECT_EQ(origins.origin, bins[k].origin) << "kind " << int(k) << ": originsOnly gives other leaves";
            EXPECT_TRUE(origins.splat.empty());
        }
        const std::vector<std::uint8_t> inKernels = addLeaves(bins[0], bins[1].origin);
        std::map<LeafKey, std::vector<std::uint32_t>> constantsOfAll;  // every leaf, its constant splats
        for (const auto& [key, splats] : all) constantsOfAll[key] = of[0].count(key) ? of[0][key] : std::vector<std::uint32_t>{};
        expectBinsEqual(bins[0], constantsOfAll);
        ASSERT_EQ(inKernels.size(), all.size());
        std::size_t L = 0;
        for (const auto& entry : all) EXPECT_EQ(inKernels[L++], std::uint8_t(of[1].count(entry.first))) << "leaf " << L;
    }
}

TEST(LeafBins, SplatBoxHoldsTheVoxelCentresWithinTheExtent) {
    Splat s;
    s.centre = Vec3d(0.0137, -0.5021, 12.25);
    s.halfExtent = Eigen::Vector3f(0.031f, 0.0049f, 0.1f);
    const double voxel = 0.01;
    const IndexBox b = splatBox(s, 1.0 / voxel);
    for (int a = 0; a < 3; ++a) {
        const double c = s.centre[a] / voxel, e = double(s.halfExtent[a]) / voxel;
        EXPECT_LE(std::abs(double(b.lo[a]) - c), e + 1e-9) << "axis " << a;
        EXPECT_LE(std::abs(double(b.hi[a]) - c), e + 1e-9) << "axis " << a;
        EXPECT_GT(std::abs(double(b.lo[a] - 1) - c), e - 1e-9) << "axis " << a;
        EXPECT_GT(std::abs(double(b.hi[a] + 1) - c), e - 1e-9) << "axis " << a;
    }
    s.centre[0] = 3e7;  // 3e9 voxels: beyond the 32-bit index range
    EXPECT_THROW(splatBox(s, 1.0 / voxel), UsageError);
}

/// The row codes this processor runs, scalar first (the reference), then SSE2 and AVX2 where built
/// and supported (usableRowCode maps the others to one of these: compared twice, harmless).
static std::vector<RowCode> rowCodes() {
    std::vector<RowCode> codes = {RowCode::Scalar};
    for (RowCode c : {RowCode::Sse2, RowCode::Avx2})
        if (usableRowCode(c) == c) codes.push_back(c);
    std::printf("[ rows ] %zu row codes; fastest %s\n", codes.size(),
                fastestRowCode() == RowCode::Avx2 ? "AVX2" : fastestRowCode() == RowCode::Sse2 ? "SSE2" : "scalar");
    return codes;
}

// Every voxel of every leaf the splat touches: amplitude P(|G (x - c)|) inside, exactly 0 outside;
// the scalar, SSE2 and AVX2 rows give the same bits; rows marked in the skip mask stay untouched.
TEST(SplatRows, KernelRowsMatchTheKernelVoxelByVoxel) {
    std::mt19937 rng(11);
    const double voxel = 0.02;
    const std::vector<RowCode> codes = rowCodes();
    std::uniform_real_distribution<double> jitter(-0.5, 0.5);
    for (int trial = 0; trial < 200; ++trial) {
        const Vec3d centre(1.3 + jitter(rng) * 0.3, -0.7 + jitter(rng) * 0.3, 0.05 + jitter(rng) * 0.3);
        const Splat s = randomKernelSplat(rng, centre, voxel);
        const IndexBox box = splatBox(s, 1.0 / voxel);
        const std::uint64_t skip = trial % 2 ? 0x00F0F0F00F0F0F00ull : 0;
        forEachLeafOf(box, [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
            const openvdb::Coord origin(int(lx * 8), int(ly * 8), int(lz * 8));
            std::vector<float> scalar(512, 0.0f);
            addSplatScalar(s, box, origin, voxel, skip, scalar.data());
            for (RowCode code : codes) {
                // on a buffer already holding values (the sum of earlier splats)
                std::vector<float> base(512), simd(512);
                for (int k = 0; k < 512; ++k) base[k] = simd[k] = float(k % 7) * 0.03125f;
                selectAddSplat(code)(s, box, origin, voxel, skip, simd.data());
                addSplatScalar(s, box, origin, voxel, skip, base.data());
                for (int k = 0; k < 512; ++k)
                    ASSERT_EQ(simd[k], base[k]) << "code " << int(code) << " trial " << trial << " voxel " << k;
            }
            for (int x = 0; x < 8; ++x)
                for (int y = 0; y < 8; ++y)
                    for (int z = 0; z < 8; ++z) {
                        const int k = 64 * x + 8 * y + z;
                        if ((skip >> (8 * x + y)) & 1u) {
                            ASSERT_EQ(scalar[k], 0.0f);
                            continue;
                        }
                        const Vec3d p = Vec3d(origin[0] + x, origin[1] + y, origin[2] + z) * voxel;
                        const double q = (s.g.cast<double>() * (p - s.centre)).norm();
                        const double want = q < 1 ? s.amplitude * splineShape(q) : 0.0;
                        if (std::abs(q - 1) < 1e-4) continue;  // float rounding decides the edge
                        ASSERT_NEAR(scalar[k], want, 2e-5) << "trial " << trial << " q " << q;
                        if (q >= 1) {
                            ASSERT_EQ(scalar[k], 0.0f);
                        }
                    }
        });
    }
}

TEST(SplatRows, ConstantSplatFillsItsSphere) {
    const double voxel = 0.01;
    Splat s;
    s.constant = true;
    s.centre = Vec3d(0.0413, 0.0377, -0.0291);
    s.halfExtent = Eigen::Vector3f::Constant(0.045f);
    s.g = Eigen::Matrix3f::Identity() / 0.045f;
    s.amplitude = 0.125f;
    const IndexBox box = splatBox(s, 1.0 / voxel);
    const std::vector<RowCode> codes = rowCodes();
    std::size_t inside = 0;
    forEachLeafOf(box, [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
        const openvdb::Coord origin(int(lx * 8), int(ly * 8), int(lz * 8));
        for (const RowCode code : codes) {
            std::vector<float> buf(512, 0.0f);
            selectAddSplat(code)(s, box, origin, voxel, 0, buf.data());
            for (int k = 0; k < 512; ++k) {
                const Vec3d p = Vec3d(origin[0] + (k >> 6), origin[1] + ((k >> 3) & 7), origin[2] + (k & 7)) * voxel;
                const double d = (p - s.centre).norm() / 0.045;
                if (std::abs(d - 1) < 1e-5) continue;
                ASSERT_EQ(buf[k], d < 1 ? s.amplitude : 0.0f) << "distance " << d;
                inside += code == RowCode::Scalar && d < 1;
            }
        }
    });
    // The voxel centres in a ball of radius 4.5 voxels: about 4/3 pi 4.5^3 = 382.
    EXPECT_NEAR(double(inside), 4.0 / 3.0 * kPi * 4.5 * 4.5 * 4.5, 40.0);
}

// The erosion by the 3^3 box against the direct test of each voxel's 27 neighbours.
TEST(InteriorLeaves, ErodedRowsMatchTheNeighbourTest) {
    std::mt19937 rng(5);
    for (int trial = 0; trial < 200; ++trial) {
        std::bernoulli_distribution above(0.9 + 0.1 * (trial % 2));  // odd trials: all above
        std::uint16_t m[10][10];
        for (auto& row : m)
            for (auto& bits : row) {
                bits = 0;
                for (int z = 0; z < 10; ++z) bits |= std::uint16_t(above(rng) << z);
            }
        std::uint64_t want = 0;
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y) {
                bool all = true;
                for (int z = 0; z < 8; ++z)
                    for (int dx = 0; dx < 3; ++dx)
                        for (int dy = 0; dy < 3; ++dy)
                            for (int dz = 0; dz < 3; ++dz) all = all && ((m[x + dx][y + dy] >> (z + dz)) & 1);
                if (all) want |= std::uint64_t(1) << (8 * x + y);
            }
        ASSERT_EQ(erodedRows(m), want) << "trial " << trial;
        if (trial % 2) {
            ASSERT_EQ(want, ~std::uint64_t(0));
        }
    }
}

// A leaf inside two overlapping constant spheres becomes a tile of their summed amplitude; a
// leaf one of whose corners is outside, or whose sum is not above the threshold, does not.
TEST(InteriorLeaves, DeepInteriorValueNeedsTheCentreAndEveryCorner) {
    const double voxel = 0.01;
    FieldSplats fs;
    for (const double x : {0.035, 0.04}) {
        Splat s;
        s.constant = true;
        s.centre = Vec3d(x, 0.035, 0.035);
        s.g = Eigen::Matrix3f::Identity() / 0.07f;  // radius 7 voxels: the leaf [0, 7]^3 inside
        s.amplitude = 0.3f;
        fs.splats.push_back(s);
    }
    const std::uint32_t index[2] = {0, 1};
    const openvdb::Coord origin(0, 0, 0);
    EXPECT_FLOAT_EQ(deepInteriorValue(fs, index, index + 2, origin, voxel, 0.5), 0.6f);
    EXPECT_EQ(deepInteriorValue(fs, index, index + 2, origin, voxel, 0.61), 0.0f);  // not above
    EXPECT_EQ(deepInteriorValue(fs, index, index + 1, origin, voxel, 0.5), 0.0f);  // one alone: 0.3
    EXPECT_EQ(deepInteriorValue(fs, index, index + 2, openvdb::Coord(8, 0, 0), voxel, 0.5), 0.0f);  // corners out
}
