// The tiling chosen before stage 1 (vdb/TileChoice.h): its counts are the ones the tiles and the
// rasteriser then see, and a frame over the memory limit runs its statistics only tile by tile.
#include "core/Errors.h"
#include "support/Lattice.h"
#include "vdb/TileChoice.h"
#include "vdb/TiledSurface.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace aniso;

namespace {
constexpr double kR = 0.025;

ParticleFrame ball() {
    return shapes::latticeFrame(kR, 14, [](const Vec3d& p) { return p.norm() <= 14 * 2 * kR; });
}
}  // namespace

// Isotropic splats are boxes of half width h, as the estimate counts every particle: the whole
// frame's estimated (leaf, splat) pairs are the rasteriser's own count, exactly.
TEST(TileChoice, PairsOfIsotropicSplatsAreTheRasterisers) {
    SurfaceSettings given;
    given.method = SurfaceMethod::Isotropic;
    for (const Vec3d& offset : {Vec3d(0, 0, 0), Vec3d(0.37, -1.9, 12.3)}) {
        ParticleFrame f = ball();
        for (Vec3d& p : f.position) p += offset;
        const ResolvedSettings s = resolveSettings(given, kR);
        StageTimer timer;
        const SurfaceResult made = reconstructSurface(f, s, timer);
        const std::vector<SurfaceSize> early = tileSizesBeforeStatistics(f, s, TileCounts{});
        ASSERT_EQ(early.size(), 1u);
        EXPECT_EQ(early[0].particles, f.size());
        EXPECT_GT(made.size.leafVisits, 0);
        EXPECT_EQ(early[0].leafVisits, made.size.leafVisits);
    }
}

// Each tile's particles are those its stage A reads (box + field halo), for several splits.
TEST(TileChoice, TileParticlesAreTheTilesFieldParticles) {
    const ParticleFrame f = ball();
    const ResolvedSettings s = resolveSettings(SurfaceSettings{}, kR);
    for (const auto& n : {std::array<int, 3>{2, 2, 2}, std::array<int, 3>{3, 1, 2}}) {
        TileCounts counts;
        counts.n = n;
        const std::vector<SurfaceSize> early = tileSizesBeforeStatistics(f, s, counts);
        StageTimer timer;
        std::vector<TileReport> reports;
        reconstructSurfaceTiled(f, s, counts, timer, &reports);
        ASSERT_EQ(early.size(), reports.size());
        for (std::size_t t = 0; t < reports.size(); ++t)
            EXPECT_EQ(early[t].particles, reports[t].fieldParticles) << "tile " << t << " of " << counts.total();
    }
}

// Under a limit below the whole frame's estimates (before stage 1 and after the rasteriser's
// counts) but above a 2^3 tile's, the frame's statistics run once per tile and never whole: the
// old guard ran them whole first and tiled on the rasteriser's refusal (one run more).
TEST(TileChoice, LimitTilesBeforeTheStatistics) {
    // A block (the rasteriser's pairs dominate the estimate), meshed without the level set.
    const ParticleFrame f = shapes::latticeFrame(kR, 22, [](const Vec3d&) { return true; });
    ResolvedSettings s = resolveSettings(SurfaceSettings{}, kR);
    s.buildLevelSet = false;
    StageTimer timer;
    const SurfaceResult whole = reconstructSurface(f, s, timer);
    const double wholeEarly = estimateSurfaceBytes(tileSizesBeforeStatistics(f, s, TileCounts{})[0]);
    s.memoryLimitBytes = std::min(wholeEarly, whole.estimatedBytes) - 1;
    // What the process holds as the tiles start, given (the model's base and the frame's
    // positions) rather than this test process's resident set, which earlier tests grew.
    const double resident = kBaseBytes + double(f.size() * sizeof(Vec3d));
    const TileChoice choice = chooseTilesBeforeStatistics(f, s, 8, resident);
    ASSERT_GE(choice.perAxis, 2);
    ASSERT_LE(choice.estimatedBytes, s.memoryLimitBytes);
    int statisticsRuns = 0;
    StageTimer counted;
    counted.setListener([&](const std::string& stage, double) { statisticsRuns += stage == "statistics"; });
    std::vector<TileReport> reports;
    const SurfaceResult tiled = reconstructSurfaceWithinMemory(f, s, counted, reports, 8, nullptr, nullptr, resident);
    ASSERT_EQ(reports.size(), std::size_t(choice.perAxis * choice.perAxis * choice.perAxis)) << "not the tiling chosen";
    int tilesWithParticles = 0;
    for (const TileReport& r : reports) {
        tilesWithParticles += r.fieldParticles > 0;
        EXPECT_GT(r.peakMiB, 0) << "tile " << r.index;
    }
    EXPECT_EQ(statisticsRuns, tilesWithParticles) << "the statistics ran whole before the tiles";
    EXPECT_EQ(tiled.mesh.triangles.size(), whole.mesh.triangles.size());
    // Nothing fits below the model's base: refused, naming the limit.
    s.memoryLimitBytes = 0.5 * kBaseBytes;
    EXPECT_THROW(chooseTilesBeforeStatistics(f, s, 3, resident), MemoryLimitError);
}
