// buildFieldSplats turns each block's statistics into splats at once (forEachStatsBlock) instead
// of keeping every particle's statistics: the splats must be those of the stage-by-stage path
// (computeNeighbourhoodStats, classifyParticles, the kernels), bit for bit, for every method
// variant, with per-particle volumes, and for 1 and 2 threads.
#include "core/CubicSpline.h"
#include "core/NeighbourGrid.h"
#include "surface/AnisotropicKernel.h"
#include "surface/Classification.h"
#include "surface/FieldSplats.h"
#include "surface/NeighbourhoodStats.h"
#include "support/SplatSettings.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <cstring>
#include <random>

using namespace aniso;

namespace {

/// A jittered ball of radius 7 spacings with a droplet apart: surface, interior, a lone particle;
/// masses and densities that vary, so the volumes do.
ParticleFrame ballFrame(double r) {
    ParticleFrame f;
    f.particle_radius = r;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> jitter(-0.3 * r, 0.3 * r), rho(900.0, 1100.0);
    for (int i = -7; i <= 7; ++i)
        for (int j = -7; j <= 7; ++j)
            for (int k = -7; k <= 7; ++k)
                if (i * i + j * j + k * k <= 49) f.position.push_back(2 * r * Vec3d(i, j, k) + Vec3d(jitter(rng), jitter(rng), jitter(rng)));
    f.position.push_back(Vec3d(40 * r, 0, 0));
    for (std::size_t i = 0; i < f.size(); ++i) {
        f.density.push_back(float(rho(rng)));
        f.mass.push_back(float(1000.0 * 8 * r * r * r));
    }
    return f;
}

/// The splats stage by stage: every particle's statistics, then the classification, then the
/// kernels (the formulas of FieldSplats.h), in cell order.
std::vector<Splat> stagewiseSplats(const ParticleFrame& f, const ResolvedSettings& s) {
    StatsOptions o;
    o.neighbourRadius = s.neighbourRadius;
    o.kernelRadius = s.kernelRadius;
    o.lambda = s.lambda;
    o.eigenSolver = s.eigenSolver;
    const NeighbourGrid grid(f.position, statsCellSize(o), std::max(s.neighbourRadius, s.kernelRadius));
    const std::vector<double> volumes = particleVolumes(f, s);
    const std::vector<NeighbourhoodStats> stats = computeNeighbourhoodStats(volumes, grid, o);
    std::vector<std::uint8_t> near(f.size(), 1);
    if (s.method == SurfaceMethod::Wang) near = classifyParticles(stats, s.eta, s.nEps);
    std::vector<Splat> out;
    for (std::uint32_t i : grid.cellOrder()) {
        const NeighbourhoodStats& st = stats[i];
        Splat sp;
        if (s.method == SurfaceMethod::Wang && !near[i] && s.wang.interiorFill) {
            sp.centre = f.position[i];
            sp.g = Eigen::Matrix3f::Identity() / float(s.kernelRadius);
            sp.halfExtent = Eigen::Vector3f::Constant(float(s.kernelRadius));
            sp.amplitude = float(st.colourValue / double(st.neighboursH));
            sp.constant = true;
        } else {
            const bool prime = s.method == SurfaceMethod::Wang && s.wang.primeMatrix;
            const KernelMatrix k = prime ? wangKernel(st, s) : yuTurkKernel(st, s);
            sp.centre = s.method == SurfaceMethod::YuTurk || near[i] ? st.smoothedCentre : f.position[i];
            sp.g = k.g.cast<float>();
            sp.halfExtent = k.halfExtent.cast<float>();
            sp.amplitude = float(volumes[i] * 8.0 / kPi * k.det);
        }
        out.push_back(sp);
    }
    return out;
}

bool sameBits(const Splat& a, const Splat& b) {
    return std::memcmp(a.centre.data(), b.centre.data(), sizeof(double) * 3) == 0 &&
           std::memcmp(a.g.data(), b.g.data(), sizeof(float) * 9) == 0 &&
           std::memcmp(a.halfExtent.data(), b.halfExtent.data(), sizeof(float) * 3) == 0 &&
           std::memcmp(&a.amplitude, &b.amplitude, sizeof(float)) == 0 && a.constant == b.constant;
}

}  // namespace

TEST(BlockSplats, EveryParticleVisitedOnceWithItsStatistics) {
    const double r = 0.01;
    const ParticleFrame f = ballFrame(r);
    const ResolvedSettings s = shapes::splatSettings(SurfaceMethod::Wang, r);
    StatsOptions o;
    o.neighbourRadius = s.neighbourRadius;
    o.kernelRadius = s.kernelRadius;
    const NeighbourGrid grid(f.position, statsCellSize(o));
    const std::vector<NeighbourhoodStats> all = computeNeighbourhoodStats(particleVolumes(f, s), grid, o);
    std::vector<std::atomic<int>> visits(f.size());
    std::atomic<int> mismatches{0};
    forEachStatsBlock(sortedParticleVolumes(f, s, grid.cellOrder()), grid, o,
                      [&](std::uint32_t begin, std::uint32_t end, const NeighbourhoodStats* st) {
                          EXPECT_LE(end - begin, 64u);
                          for (std::uint32_t q = begin; q < end; ++q) {
                              const std::uint32_t i = grid.cellOrder()[q];
                              ++visits[i];
                              const NeighbourhoodStats& a = st[q - begin];
                              const NeighbourhoodStats& b = all[i];
                              if (a.smoothedCentre != b.smoothedCentre || a.eigenvalues != b.eigenvalues ||
                                  a.eigenvectors != b.eigenvectors || a.neighboursL != b.neighboursL ||
                                  a.neighboursH != b.neighboursH || a.colourValue != b.colourValue)
                                  ++mismatches;
                          }
                      });
    for (std::size_t i = 0; i < f.size(); ++i) EXPECT_EQ(visits[i].load(), 1) << "particle " << i;
    EXPECT_EQ(mismatches.load(), 0);
}

TEST(BlockSplats, SplatsEqualTheStageByStagePathBitForBit) {
    const double r = 0.01;
    const ParticleFrame f = ballFrame(r);
    struct Variant {
        const char* name;
        SurfaceMethod method;
        ResolvedSettings::WangParts parts;
    };
    const Variant variants[] = {{"yu-turk", SurfaceMethod::YuTurk, {}},
                                {"wang", SurfaceMethod::Wang, {}},
                                {"wang: no fill, G", SurfaceMethod::Wang, {false, false, false, false}},
                                {"wang: no fill, G'", SurfaceMethod::Wang, {true, false, false, false}}};
    for (const Variant& v : variants) {
        ResolvedSettings s = shapes::splatSettings(v.method, r);
        s.wang = v.parts;
        const std::vector<Splat> expected = stagewiseSplats(f, s);
        for (int threads : {1, 2}) {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
            StageTimer t;
            const FieldSplats got = buildFieldSplats(f, s, t);
            ASSERT_EQ(got.splats.size(), expected.size()) << v.name;
            std::size_t differ = 0, constant = 0;
            for (std::size_t q = 0; q < expected.size(); ++q) {
                differ += !sameBits(got.splats[q], expected[q]);
                constant += expected[q].constant;
            }
            EXPECT_EQ(differ, 0u) << v.name << ", " << threads << " threads";
            if (v.parts.interiorFill) EXPECT_EQ(got.interior, constant) << v.name;  // else interior ones get kernels
            EXPECT_EQ(got.nearSurface + got.interior, f.size()) << v.name;
            if (v.method == SurfaceMethod::Wang && v.parts.interiorFill) EXPECT_GT(constant, 0u) << v.name;
        }
    }
}
