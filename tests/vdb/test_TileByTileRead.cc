// An H5Part frame read tile by tile (cache/H5PartTileReader.h) == the same frame read whole, for
// the tiled pipeline (vdb/TiledSurface.h): the grids' bytes, the mesh's vertices, triangles and
// velocities in the same order (the same tiles in the same order: identical, not only as sets),
// the tiles' particles; validation with the same error text; dropped particles the same.
// Reads in runs of 1,000 particles, so a tile's particles come from several runs.
#include "cache/H5PartCache.h"
#include "cache/H5PartTileReader.h"
#include "core/Errors.h"
#include "core/ParticleValidation.h"
#include "formats/ParticleFileReader.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/TileChoice.h"
#include "vdb/TiledSurface.h"
#include "support/GridBytes.h"

#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

using namespace aniso;

namespace {

constexpr std::size_t kRun = 1000;  // particles a read: dam_break f9 is 6,859, so 7 runs

/// dam_break f9 with a velocity (a spin), density, mass, id and an extra array, as H5Part.
std::string writeFrame(const std::string& name, const std::function<void(ParticleFrame&)>& edit = {}) {
    ParticleFrame f = readParticleFile(std::string(ANISO_TEST_DATA_DIR) + "/external/dam_break_frame_9_6859_particles.bgeo");
    f.velocity.clear(), f.density.clear(), f.mass.clear(), f.id.clear(), f.extra.clear();
    for (std::size_t i = 0; i < f.size(); ++i) {
        const Vec3d& p = f.position[i];
        f.velocity.push_back(Vec3f(float(-p.y()), float(p.x()), 0.5f));
        f.density.push_back(float(1000 + (i % 7)));
        f.mass.push_back(float(0.01 * (1 + (i % 3))));
        f.id.push_back(std::int64_t(i));
        f.extra["temperature"].push_back(double(i));
    }
    f.particle_radius = 0.025;
    f.frame = 9;
    if (edit) edit(f);
    const std::string path = (std::filesystem::temp_directory_path() / ("tile_by_tile_" + name + "_" +
                                                                        std::to_string(::getpid()) + ".h5part")).string();
    writeH5Part(path, f);
    return path;
}

ResolvedSettings settings(bool velocities = true) {
    SurfaceSettings s;
    s.particleRadius = 0.025;
    s.voxelSize = Length{0.75, true};
    ResolvedSettings r = resolveSettings(s, 0.025);
    r.buildVelocities = velocities;
    return r;
}

void expectSameTiled(ParticleFrame whole, const H5PartTileReader& reader, const ResolvedSettings& s, const std::string& name) {
    for (const auto& n : {std::array<int, 3>{2, 1, 1}, std::array<int, 3>{2, 2, 2}}) {
        const std::string what = name + " " + std::to_string(n[0] * n[1] * n[2]) + " tiles";
        TileCounts counts;
        counts.n = n;
        StageTimer t0, t1;
        std::vector<TileReport> r0, r1;
        const SurfaceResult a = reconstructSurfaceTiled(whole, s, counts, t0, &r0);
        const SurfaceResult b = reconstructSurfaceTiled(reader, s, counts, t1, &r1);
        EXPECT_TRUE(treeBytesOrNone(a.grids->density) == treeBytesOrNone(b.grids->density)) << what << ": density";
        EXPECT_TRUE(treeBytesOrNone(a.grids->surface) == treeBytesOrNone(b.grids->surface)) << what << ": surface";
        EXPECT_TRUE(treeBytesOrNone(a.grids->velocity) == treeBytesOrNone(b.grids->velocity)) << what << ": v";
        EXPECT_TRUE(a.grids->velocity != nullptr) << what << ": no v to compare";
        EXPECT_EQ(a.particles, b.particles) << what;
        EXPECT_EQ(a.nearSurfaceParticles, b.nearSurfaceParticles) << what;
        EXPECT_TRUE(a.mesh.vertices == b.mesh.vertices) << what << ": vertices (in order)";
        EXPECT_TRUE(a.mesh.triangles == b.mesh.triangles) << what << ": triangles (in order)";
        EXPECT_TRUE(a.mesh.velocities == b.mesh.velocities) << what << ": vertex velocities";
        EXPECT_GT(a.mesh.triangles.size(), 1000u) << what;
        ASSERT_EQ(r0.size(), r1.size()) << what;
        for (std::size_t i = 0; i < r0.size(); ++i) {
            EXPECT_EQ(r0[i].fieldParticles, r1[i].fieldParticles) << what << " tile " << i;
            EXPECT_EQ(r0[i].velocityParticles, r1[i].velocityParticles) << what << " tile " << i;
            EXPECT_EQ(r0[i].readParticles, 0u) << what << " tile " << i << ": from memory";
            EXPECT_EQ(r1[i].readParticles, r1[i].fieldParticles + r1[i].velocityParticles) << what << " tile " << i;
            EXPECT_LT(r1[i].fieldParticles, whole.size()) << what << " tile " << i << ": not a part of the frame";
        }
    }
}

std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "no InputError";
}

}  // namespace

TEST(TileByTileRead, SameSurfaceAsWholeRead) {
    openvdb::initialize();
    const std::string path = writeFrame("same");
    ParticleFrame whole = readH5PartStep(path, 0);
    ASSERT_EQ(validateFrame(whole, path, false), 0u);
    H5PartTileReader reader(path, std::nullopt, kRun);
    EXPECT_EQ(reader.validate(path, false), 0u);
    EXPECT_EQ(reader.size(), whole.size());
    EXPECT_TRUE(reader.hasVelocity());
    EXPECT_EQ(reader.attributes().frame, 9);
    // Every particle once, in order, in runs.
    std::vector<Vec3d> visited;
    reader.forEachPositionRun([&](const Vec3d* p, std::size_t n) {
        EXPECT_LE(n, kRun);
        visited.insert(visited.end(), p, p + n);
    });
    EXPECT_TRUE(visited == whole.position);
    expectSameTiled(whole, reader, settings(), "dam_break f9");
    // The same through a frame attribute (readH5PartFrame's step choice).
    H5PartTileReader byFrame(path, std::int64_t(9), kRun);
    byFrame.validate(path, false);
    EXPECT_EQ(byFrame.size(), whole.size());
    EXPECT_NE(errorOf([&] { H5PartTileReader none(path, std::int64_t(10)); }).find("frame 10: not in this file"),
              std::string::npos);
    std::filesystem::remove(path);
}

TEST(TileByTileRead, NonFiniteParticleGivesTheWholeReadsError) {
    // A NaN position in the middle of the frame (one tile's), a non-finite velocity and mass elsewhere.
    const std::string path = writeFrame("nan", [](ParticleFrame& f) {
        f.position[3500].x() = std::numeric_limits<double>::quiet_NaN();
        f.velocity[4100].y() = std::numeric_limits<float>::infinity();
        f.mass[6000] = std::numeric_limits<float>::quiet_NaN();
    });
    ParticleFrame whole = readH5PartStep(path, 0);
    const std::string expected = errorOf([&] { ParticleFrame f = whole; validateFrame(f, path, false); });
    ASSERT_NE(expected.find("3 particles with non-finite positions or velocity or mass, first at index 3500"), std::string::npos)
        << expected;
    H5PartTileReader reader(path, std::nullopt, kRun);
    EXPECT_EQ(errorOf([&] { reader.validate(path, false); }), expected);

    // Dropped: the same particles out, the same surfaces.
    const std::size_t dropped = validateFrame(whole, path, true);
    H5PartTileReader dropping(path, std::nullopt, kRun);
    EXPECT_EQ(dropping.validate(path, true), dropped);
    EXPECT_EQ(dropped, 3u);
    EXPECT_EQ(dropping.size(), whole.size());
    expectSameTiled(whole, dropping, settings(), "dam_break f9 with 3 dropped");
    std::filesystem::remove(path);
}

TEST(TileByTileRead, WithinMemoryChoosesFromTheSamePass) {
    openvdb::initialize();
    const std::string path = writeFrame("choice");
    ParticleFrame whole = readH5PartStep(path, 0);
    validateFrame(whole, path, false);
    H5PartTileReader reader(path, std::nullopt, kRun);
    reader.validate(path, false);
    const ResolvedSettings s = settings(false);
    for (int k : {1, 2, 3}) {
        TileCounts counts;
        counts.n = {k, k, k};
        const std::vector<SurfaceSize> a = tileSizesBeforeStatistics(whole, s, counts);
        const std::vector<SurfaceSize> b = tileSizesBeforeStatistics(reader, s, counts);
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t t = 0; t < a.size(); ++t) {
            EXPECT_EQ(a[t].particles, b[t].particles) << k << "^3 tile " << t;
            EXPECT_EQ(a[t].leafVisits, b[t].leafVisits) << k << "^3 tile " << t;
        }
    }
    std::filesystem::remove(path);
}
