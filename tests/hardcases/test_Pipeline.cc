// Hard scenes through the whole pipeline (the one OpenVDB-including hard-case source): finite
// output, no NaN in any grid, a sensible mesh. Sheet and line, droplets below N_eps, piles of
// duplicates, a dense clump, scenes far from the origin, tiny and huge scales, the memory guard.
#include "core/Errors.h"
#include "core/MemoryBudget.h"
#include "core/ResourceUsage.h"
#include "support/Lattice.h"
#include "support/MeshMetrics.h"
#include "core/CubicSpline.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/SurfacePipeline.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

using namespace aniso;

namespace {

constexpr double kR = 0.025;

SurfaceResult reconstruct(const ParticleFrame& f, SurfaceMethod m = SurfaceMethod::Wang, double r = kR,
                          double maxVoxels = 2e9, double voxelInRadii = 0.5, bool levelSet = true) {
    SurfaceSettings s;
    s.method = m;
    s.maxVoxels = maxVoxels;
    s.voxelSize = Length{voxelInRadii, true};
    StageTimer t;
    ResolvedSettings rs = resolveSettings(s, r);
    rs.buildLevelSet = levelSet;
    return reconstructSurface(f, rs, t);
}

ParticleFrame frameOf(std::vector<Vec3d> p, double r = kR) {
    ParticleFrame f;
    f.particle_radius = r;
    f.position = std::move(p);
    return f;
}

/// Every active and inactive value of both grids is finite; the mesh's vertices and normals too.
void expectFinite(const SurfaceResult& res, const std::string& what) {
    for (const openvdb::FloatGrid::Ptr& g : {res.grids->density, res.grids->surface}) {
        if (!g) continue;
        std::size_t bad = 0;
        for (auto it = g->cbeginValueAll(); it; ++it) bad += !std::isfinite(*it);
        EXPECT_EQ(bad, 0u) << what << ": non-finite values in grid " << g->getName();
    }
    std::size_t bad = 0;
    for (const auto& v : res.mesh.vertices) bad += !v.allFinite();
    for (const auto& n : res.mesh.normals) bad += !n.allFinite();
    EXPECT_EQ(bad, 0u) << what << ": non-finite mesh vertices or normals";
}

double volumeInR3(const SurfaceResult& res, double r = kR) { return shapes::signedVolume(res.mesh) / (r * r * r); }

}  // namespace

// A sheet one particle thick stays a closed thin surface (both faces), for the anisotropic methods.
TEST(HardPipeline, SheetIsAClosedThinSurface) {
    std::vector<Vec3d> p;
    for (int i = -12; i <= 12; ++i)
        for (int j = -12; j <= 12; ++j) p.emplace_back(i * 2 * kR, j * 2 * kR, 0.0);
    for (SurfaceMethod m : {SurfaceMethod::Wang, SurfaceMethod::YuTurk, SurfaceMethod::Isotropic}) {
        const SurfaceResult res = reconstruct(frameOf(p), m);
        expectFinite(res, methodName(m));
        EXPECT_TRUE(shapes::isClosedManifold(res.mesh)) << methodName(m);
        EXPECT_EQ(shapes::componentCount(res.mesh), 1) << methodName(m);
        double maxZ = 0, sumZ = 0;
        std::size_t top = 0;
        for (std::size_t i = 0; i < res.mesh.vertices.size(); ++i) {
            const Eigen::Vector3d v = res.mesh.worldVertex(i);
            maxZ = std::max(maxZ, std::fabs(v.z()));
            if (std::fabs(v.x()) < 15 * kR && std::fabs(v.y()) < 15 * kR && v.z() > 0) sumZ += v.z(), ++top;
        }
        std::printf("[ sheet ] %-10s half thickness %.2f r (max %.2f r), volume %.0f r^3 (%zu particles x 8 r^3 = %zu)\n",
                    methodName(m), top ? sumZ / top / kR : 0.0, maxZ / kR, volumeInR3(res), p.size(), 8 * p.size());
        ASSERT_GT(top, 0u);
        EXPECT_GT(sumZ / top, 0.3 * kR) << methodName(m);  // thin, but not collapsed
        EXPECT_LT(maxZ, 4.0 * kR) << methodName(m);
    }
}

// A line of particles gives a closed tube.
TEST(HardPipeline, LineIsAClosedTube) {
    std::vector<Vec3d> p;
    for (int i = 0; i < 40; ++i) p.emplace_back(i * 2 * kR, 0.0, 0.0);
    for (SurfaceMethod m : {SurfaceMethod::Wang, SurfaceMethod::YuTurk}) {
        const SurfaceResult res = reconstruct(frameOf(p), m);
        expectFinite(res, methodName(m));
        EXPECT_TRUE(shapes::isClosedManifold(res.mesh)) << methodName(m);
        EXPECT_EQ(shapes::componentCount(res.mesh), 1) << methodName(m);
        double maxRadial = 0;
        for (std::size_t i = 0; i < res.mesh.vertices.size(); ++i)
            maxRadial = std::max(maxRadial, std::hypot(res.mesh.worldVertex(i).y(), res.mesh.worldVertex(i).z()));
        std::printf("[ line ] %-10s tube radius up to %.2f r, volume %.0f r^3\n", methodName(m), maxRadial / kR, volumeInR3(res));
        EXPECT_LT(maxRadial, 2.0 * kR);
        EXPECT_GT(maxRadial, 0.5 * kR);
    }
}

// Below N_eps: isotropic kernels of radius k_n h = 2 r. A single particle is a droplet whose
// volume is its own (2r)^3 to 15 %; a pair and a small cluster one closed droplet each.
TEST(HardPipeline, DropletsBelowNepsHaveTheRightSize) {
    std::vector<Vec3d> cluster;  // 2 x 2 x 2 at the rest spacing, and two more on one face
    for (int i = 0; i < 8; ++i) cluster.emplace_back(2 * kR * (i & 1), 2 * kR * ((i >> 1) & 1), 2 * kR * (i >> 2));
    cluster.emplace_back(4 * kR, 0, 0);
    cluster.emplace_back(4 * kR, 2 * kR, 0);
    struct Case { const char* name; std::vector<Vec3d> p; double lo, hi; };
    const Case cases[] = {
        {"single", {Vec3d(0.31, -0.17, 0.05)}, 0.75, 1.15},  // measured 0.84: radius 1.17 r
        {"pair", {Vec3d::Zero(), Vec3d(2 * kR, 0, 0)}, 0.75, 1.25},
        {"cluster of 10", cluster, 0.6, 1.25},
    };
    for (const Case& c : cases) {
        const SurfaceResult res = reconstruct(frameOf(c.p));
        expectFinite(res, c.name);
        EXPECT_TRUE(shapes::isClosedManifold(res.mesh)) << c.name;
        EXPECT_EQ(shapes::componentCount(res.mesh), 1) << c.name;
        const double ratio = volumeInR3(res) / (8.0 * double(c.p.size()));
        std::printf("[ droplet ] %-14s volume / (N (2r)^3) = %.3f\n", c.name, ratio);
        EXPECT_GT(ratio, c.lo) << c.name;
        EXPECT_LT(ratio, c.hi) << c.name;
    }
}

// Piles of coincident duplicates, and 10,000 particles within one spacing.
TEST(HardPipeline, DuplicatesAndDenseClump) {
    const Vec3d at(0.4, 0.1, -0.2);
    const SurfaceResult pile = reconstruct(frameOf(std::vector<Vec3d>(1000, at)));
    expectFinite(pile, "pile");
    EXPECT_TRUE(shapes::isClosedManifold(pile.mesh));
    EXPECT_EQ(shapes::componentCount(pile.mesh), 1);
    double reach = 0;  // the support is k_n h = 2 r; marching cubes may place a vertex a voxel out
    for (std::size_t i = 0; i < pile.mesh.vertices.size(); ++i) reach = std::max(reach, (pile.mesh.worldVertex(i) - at).norm());
    EXPECT_LT(reach, 2.0 * kR + 0.5 * kR);

    const std::vector<Vec3d> p = shapes::uniformClump(10000, 2 * kR, 5);
    const double before = currentMemoryMiB();
    const auto t0 = std::chrono::steady_clock::now();
    const SurfaceResult clump = reconstruct(frameOf(p));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("[ clump ] 10,000 particles in one spacing: %.2f s, peak memory +%.0f MiB, %zu triangles\n", seconds,
                peakMemoryMiB() - before, clump.mesh.triangles.size());
    expectFinite(clump, "clump");
    EXPECT_TRUE(shapes::isClosedManifold(clump.mesh));
    EXPECT_LT(seconds, 30.0);
    EXPECT_LT(peakMemoryMiB() - before, 400.0);
}

// Far from the origin: the scene shifted by 1e5 and 1e7 (whole voxels) gives the same level set
// in index space, and the same mesh within 0.01 r (its vertices are float32 relative to a local
// origin; before, float32 world positions: 0.0078 at 1e5, 1 unit at 1e7). Positions are
// float32-rounded at 1e5 (the cache's float32: ulp 0.0078 = 0.31 r, compared with the origin
// scene made of the same rounded offsets); at 1e7 float32 cannot hold the scene (ulp 1 = 40 r:
// the command refuses it, HardPrecision in test_BadFiles.cc), so there positions are float64.
// Beyond 2^31 voxels from the origin, a clear error names the 32-bit VDB index limit.
void farFromTheOrigin(const std::vector<double>& shifts, bool beyond, bool levelSet) {
    ParticleFrame base = shapes::latticeFrame(kR, 6, [](const Vec3d& q) { return q.norm() <= 5 * 2 * kR + 1e-9; });
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> j(-0.1 * kR, 0.1 * kR);
    for (auto& q : base.position) q += Vec3d(j(rng), j(rng), j(rng));
    for (double shift : shifts) {
        const Vec3d offset(shift, -shift, 0.5 * shift);  // whole voxels: 0.0125 divides each
        ParticleFrame far = base, near = base;
        for (std::size_t i = 0; i < base.size(); ++i) {
            Vec3d q = base.position[i] + offset;
            if (shift < 1e6) q = q.cast<float>().cast<double>();  // the float32 cache
            far.position[i] = q;
            near.position[i] = q - offset;  // exact in double
        }
        far.position_is_double = shift > 1e6;
        const SurfaceResult a = reconstruct(near), b = reconstruct(far);
        expectFinite(b, "far");
        EXPECT_EQ(a.activeVoxels, b.activeVoxels) << shift;
        EXPECT_EQ(a.mesh.triangles.size(), b.mesh.triangles.size()) << shift;
        // The level sets agree voxel by voxel in index space.
        const openvdb::Coord d(int(std::lround(offset.x() / (0.5 * kR))), int(std::lround(offset.y() / (0.5 * kR))),
                               int(std::lround(offset.z() / (0.5 * kR))));
        // Near the surface (within 1.5 voxels): the band's outer edge is placed from float32 mesh
        // vertices (MeshField.cc), so at 1e5 it may differ by a voxel; the values there do not.
        auto acc = b.grids->surface->getConstAccessor();
        double maxDiff = 0;
        for (auto it = a.grids->surface->cbeginValueOn(); it; ++it)
            if (std::fabs(*it) < 1.5 * 0.5 * kR) {
                const double diff = std::fabs(*it - acc.getValue(it.getCoord() + d));
                maxDiff = std::max(maxDiff, diff);
            }
        double maxFog = 0;
        {
            auto fa = b.grids->density->getConstAccessor();
            for (auto it = a.grids->density->cbeginValueOn(); it; ++it)
                maxFog = std::max(maxFog, double(std::fabs(*it - fa.getValue(it.getCoord() + d))));
        }
        std::printf("[ far ] shift %.0e: colour field differs by %.2e\n", shift, maxFog);
        EXPECT_LT(maxFog, 1e-4) << shift;
        double maxVertex = 0;
        ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size()) << shift;
        for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i)
            maxVertex = std::max(maxVertex, (b.mesh.worldVertex(i) - offset - a.mesh.worldVertex(i)).norm());
        std::printf("[ far ] shift %.0e: level set differs by %.2e (world units), vertices by %.3g r\n", shift,
                    maxDiff, maxVertex / kR);
        if (levelSet) { EXPECT_LT(maxDiff, 1e-3 * kR) << shift; }
        EXPECT_LT(maxVertex, 0.01 * kR) << shift;
    }
    if (!beyond) return;
    // 1e8 / 0.0125 = 8e9 voxels > 2^31: refused with the limit named, before any grid exists.
    ParticleFrame far8 = base;
    for (auto& q : far8.position) q += Vec3d(1e8, 0, 0);
    far8.position_is_double = true;
    try {
        reconstruct(far8);
        ADD_FAILURE() << "no error beyond the index range";
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("32-bit VDB index range"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("2^31"), std::string::npos) << e.what();
    }
}

// The colour field and the mesh match at 1e5 (measured: field 2.4e-7, vertices within one
// float32 ulp); the level set too, below.
TEST(HardPipeline, FarFromTheOrigin) { farFromTheOrigin({1e5}, true, false); }

// The level set is built in index space (the mesh relative to a voxel, vdb/MeshLevelSet), so at 1e5
// it matches the origin scene's (it was placed from float32 mesh vertices before, 0.6 voxel
// apart there, and differed by up to 1.3 r within 1.5 voxels of the surface).
TEST(HardPipeline, FarFromTheOriginLevelSetMatches) { farFromTheOrigin({1e5}, false, true); }

// At 1e7 with float64 positions the level set matches too (float32 mesh vertices are 1 unit,
// 80 voxels, apart there: the band used to come from them and OpenVDB threw).
TEST(HardPipeline, FarFromTheOrigin1e7Float64) { farFromTheOrigin({1e7}, false, true); }

// Radius 1e-4 and 1e3 give the mesh of radius 1, scaled. (1e-5: below.)
void sameMeshAtScales(const std::vector<double>& radii) {
    ParticleFrame unit = shapes::paperSphere(1.0);
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> j(-0.1, 0.1);
    for (auto& q : unit.position) q += Vec3d(j(rng), j(rng), j(rng));
    const SurfaceResult ref = reconstruct(unit, SurfaceMethod::Wang, 1.0);
    ASSERT_TRUE(shapes::isClosedManifold(ref.mesh));
    for (double r : radii) {
        ParticleFrame f = unit;
        f.particle_radius = r;
        for (auto& q : f.position) q *= r;
        const SurfaceResult res = reconstruct(f, SurfaceMethod::Wang, r, 2e9, 0.5, false);  // mesh only
        expectFinite(res, "scale");
        ASSERT_EQ(res.mesh.vertices.size(), ref.mesh.vertices.size()) << r;
        ASSERT_EQ(res.mesh.triangles.size(), ref.mesh.triangles.size()) << r;
        double maxDiff = 0;
        for (std::size_t i = 0; i < ref.mesh.vertices.size(); ++i)
            maxDiff = std::max(maxDiff, (res.mesh.vertices[i].cast<double>() / r - ref.mesh.vertices[i].cast<double>()).norm());
        std::printf("[ scale ] r = %g: vertices / r differ from r = 1 by %.2e r\n", r, maxDiff);
        EXPECT_LT(maxDiff, 1e-3);
        EXPECT_NEAR(volumeInR3(res, r) / volumeInR3(ref, 1.0), 1.0, 1e-4);
    }
}

TEST(HardPipeline, TinyAndHugeScalesGiveTheSameMesh) { sameMeshAtScales({1e-4, 1e3}); }

// r = 1e-5 puts the voxel (0.5 r = 5e-6) below OpenVDB's smallest linear transform (voxel^3 >=
// 3e-15, i.e. 1.44e-5): a .vdb cannot hold it, a clear UsageError naming the limit, before any work.
TEST(HardPipeline, VoxelBelowOpenVdbLimitIsAClearError) {
    ParticleFrame f = shapes::paperSphere(1e-5);
    try {
        reconstruct(f, SurfaceMethod::Wang, 1e-5);
        ADD_FAILURE() << "no error";
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("smallest voxel OpenVDB accepts"), std::string::npos) << e.what();
    }
}

// Below OpenVDB's smallest voxel the pipeline meshes in units of the particle radius and scales
// the vertices back: an OBJ at r = 1e-5 is the mesh of r = 1, scaled.
TEST(HardPipeline, RadiusOneE5GivesTheSameMesh) { sameMeshAtScales({1e-5}); }

// A voxel size far too small, or a --max-voxels below the need: MemoryLimitError before the grid is
// allocated, quickly, without a memory spike.
TEST(HardPipeline, MemoryGuardRefusesBeforeAllocating) {
    const ParticleFrame f = shapes::paperCube(kR);
    const double before = currentMemoryMiB();
    const auto t0 = std::chrono::steady_clock::now();
    try {
        reconstruct(f, SurfaceMethod::Wang, kR, 2e9, 2e-3);  // voxel 0.002 r: ~1e14 voxels
        ADD_FAILURE() << "tiny voxel accepted";
    } catch (const MemoryLimitError& e) {
        EXPECT_NE(std::string(e.what()).find("larger voxel size"), std::string::npos) << e.what();
    }
    try {
        reconstruct(f, SurfaceMethod::Wang, kR, 1e4);
        ADD_FAILURE() << "a voxel cap of 1e4 accepted";
    } catch (const MemoryLimitError& e) {
        EXPECT_NE(std::string(e.what()).find("voxel cap is 1e+04"), std::string::npos) << e.what();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("[ guard ] refused in %.3f s, peak memory +%.0f MiB\n", seconds, peakMemoryMiB() - before);
    EXPECT_LT(seconds, 5.0);
    EXPECT_LT(peakMemoryMiB() - before, 200.0);
}

// The memory limit: a frame whose estimate (surface/SurfaceMemory.h) is above it is refused
// before the leaves are allocated, naming the estimate and the limit; at the estimate it is made.
// The guard sees the same counts as the result reports (particles, leaf visits, allocated voxels).
TEST(HardPipeline, MemoryLimitRefusesBeforeTheLeaves) {
    const ParticleFrame f = shapes::paperCube(kR);
    ResolvedSettings rs = resolveSettings(SurfaceSettings{}, kR);
    StageTimer t;
    const SurfaceResult made = reconstructSurface(f, rs, t);
    ASSERT_GT(made.size.allocatedVoxels, 0);
    EXPECT_EQ(made.size.particles, f.size());
    EXPECT_GE(made.size.allocatedVoxels, double(made.leafNodes) * 512.0);  // tiles are leaves not kept
    EXPECT_DOUBLE_EQ(made.estimatedBytes, estimateSurfaceBytes(made.size));
    rs.memoryLimitBytes = made.estimatedBytes;
    EXPECT_NO_THROW(reconstructSurface(f, rs, t));
    // Above the particles' and pairs' share, below the whole: refused at the second check.
    SurfaceSize early = made.size;
    early.allocatedVoxels = early.kernelVoxels = 0;
    ASSERT_LT(estimateSurfaceBytes(early), made.estimatedBytes);
    rs.memoryLimitBytes = 0.5 * (estimateSurfaceBytes(early) + made.estimatedBytes);
    try {
        reconstructSurface(f, rs, t);
        ADD_FAILURE() << "accepted above the memory limit";
    } catch (const MemoryLimitError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("needs an estimated " + formatGiB(made.estimatedBytes)), std::string::npos) << m;
        EXPECT_NE(m.find("memory limit of " + formatGiB(rs.memoryLimitBytes)), std::string::npos) << m;
    }
}

// A mesh-only run (no level set) frees the colour field before the smoothing, its memory peak
// (ResolvedSettings::keepColourField = false, as vdb_aniso_mesh sets it without --vdb): the
// result has no field and exactly the mesh of a run that keeps it.
TEST(HardPipeline, MeshOnlyRunFreesTheFieldAndKeepsTheMesh) {
    const ParticleFrame f = shapes::paperSphere(kR);
    SurfaceSettings s;
    ResolvedSettings rs = resolveSettings(s, kR);
    rs.buildLevelSet = false;
    StageTimer t;
    rs.keepColourField = true;
    const SurfaceResult kept = reconstructSurface(f, rs, t);
    rs.keepColourField = false;
    const SurfaceResult freed = reconstructSurface(f, rs, t);
    ASSERT_TRUE(kept.grids->density);
    EXPECT_FALSE(freed.grids->density);
    ASSERT_GT(kept.mesh.triangles.size(), 1000u);
    EXPECT_EQ(kept.mesh.triangles, freed.mesh.triangles);
    EXPECT_EQ(kept.mesh.vertices, freed.mesh.vertices);
    EXPECT_EQ(kept.mesh.normals, freed.mesh.normals);
    EXPECT_EQ(kept.activeVoxels, freed.activeVoxels);
}
