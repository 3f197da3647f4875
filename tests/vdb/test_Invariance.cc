// Output does not depend on where the scene is or how many threads run.
#include "support/Lattice.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/SurfacePipeline.h"
#include "io/MeshWriter.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

using namespace aniso;

namespace {
constexpr double kR = 0.025;

ParticleFrame droplet(const Vec3d& offset) {
    ParticleFrame f = shapes::latticeFrame(kR, 7, [](const Vec3d& p) { return p.norm() <= 6.5 * 2 * kR; });
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> j(-0.2 * kR, 0.2 * kR);
    for (auto& p : f.position) p += offset + Vec3d(j(rng), j(rng), j(rng));
    return f;
}

SurfaceResult run(const ParticleFrame& f, SurfaceMethod m) {
    SurfaceSettings s;
    s.method = m;
    StageTimer t;
    return reconstructSurface(f, resolveSettings(s, kR), t);
}

VdbWriteOptions withDensity() {
    VdbWriteOptions o;
    o.withDensity = true;
    return o;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

// Shifted by 1e4 (a whole number of voxels), the mesh is the same within 0.001 r: its vertices are
// float32 relative to a local origin near the droplet (before, float32 world positions at 1e4:
// 2 ulp = 0.002 = 0.08 r, more after the smoothing).
TEST(Invariance, Translation) {
    const Vec3d shift(1e4, -1e4, 1e4);
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
        const SurfaceResult a = run(droplet(Vec3d::Zero()), m), b = run(droplet(shift), m);
        ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size()) << methodName(m);
        ASSERT_EQ(a.mesh.triangles, b.mesh.triangles) << methodName(m);
        double maxDiff = 0;
        for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i)
            maxDiff = std::max(maxDiff, (b.mesh.worldVertex(i) - shift - a.mesh.worldVertex(i)).cwiseAbs().maxCoeff());
        std::printf("[ translation ] %s: vertices at 1e4 differ by %.2e r\n", methodName(m), maxDiff / kR);
        EXPECT_LE(maxDiff, 1e-3 * kR) << methodName(m);
    }
}

// 1 and 2 threads write byte-identical .vdb and .obj files.
TEST(Invariance, ThreadCountGivesIdenticalFiles) {
    const auto dir = std::filesystem::temp_directory_path() / ("aniso_threads_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::ZhuBridson, SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
        std::string files[2][2];
        for (int threads : {1, 2}) {
            tbb::global_control c(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
            const SurfaceResult res = run(droplet(Vec3d(0.3, 0.1, -0.2)), m);
            const std::string base = (dir / (std::string(methodName(m)) + std::to_string(threads))).string();
            writeVdb(res, base + ".vdb", withDensity());
            writeObj(res.mesh, base + ".obj");
            files[threads - 1][0] = slurp(base + ".vdb");
            files[threads - 1][1] = slurp(base + ".obj");
        }
        EXPECT_GT(files[0][0].size(), 1000u);
        EXPECT_TRUE(files[0][0] == files[1][0]) << methodName(m) << ": .vdb differs";
        EXPECT_TRUE(files[0][1] == files[1][1]) << methodName(m) << ": .obj differs";
    }
    std::filesystem::remove_all(dir);
}

// The written .vdb holds a level set named "surface", negative inside, and the density fog.
TEST(Invariance, VdbContents) {
    const auto path = (std::filesystem::temp_directory_path() / ("aniso_contents_" + std::to_string(::getpid()) + ".vdb")).string();
    const SurfaceResult res = run(droplet(Vec3d::Zero()), SurfaceMethod::Wang);
    writeVdb(res, path, withDensity());
    openvdb::io::File file(path);
    file.open();
    auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("surface"));
    auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("density"));
    file.close();
    std::filesystem::remove(path);
    ASSERT_TRUE(surface && density);
    EXPECT_EQ(surface->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(density->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_LT(surface->tree().getValue(openvdb::Coord(0, 0, 0)), 0.0f);
    EXPECT_FLOAT_EQ(surface->background(), 3.0f * float(surface->voxelSize()[0]));  // half width 3 voxels
    EXPECT_GT(surface->tree().getValue(openvdb::Coord(0, 0, 400)), 0.0f);           // far outside
    // |grad d| = 1 near the zero crossing (a signed distance, not a scaled field).
    int k = 0;
    while (k < 100 && surface->tree().getValue(openvdb::Coord(0, 0, k)) < 0.0f) ++k;
    const float dz = surface->tree().getValue(openvdb::Coord(0, 0, k)) - surface->tree().getValue(openvdb::Coord(0, 0, k - 1));
    EXPECT_NEAR(dz / surface->voxelSize()[0], 1.0, 0.15);
    EXPECT_GT(density->tree().getValue(openvdb::Coord(0, 0, 0)), 0.5f);
}
