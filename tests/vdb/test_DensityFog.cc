// The .vdb's `density` is a fog volume in [0, 1], 0.5 on the surface (issue 16, point 3).
#include "../cache/TestDir.h"
#include "support/Lattice.h"
#include "vdb/DensityFog.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/SurfacePipeline.h"

#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace aniso;

namespace {
constexpr double kR = 0.025;

class DensityFog : public TestDir {};

/// The paper's sphere of 925 particles, meshed without smoothing (the mesh is the field's iso
/// surface itself), with every grid.
SurfaceResult sphere(SurfaceMethod method) {
    SurfaceSettings s;
    s.method = method;
    s.meshSmoothingIterations = 0;
    ResolvedSettings r = resolveSettings(s, kR);
    r.buildLevelSet = true;
    StageTimer t;
    return reconstructSurface(shapes::paperSphere(kR), r, t);
}

openvdb::FloatGrid::Ptr readDensity(const std::string& path) {
    openvdb::initialize();
    openvdb::io::File file(path);
    file.open();
    auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("density"));
    file.close();
    return grid;
}
}  // namespace

// Written by writeVdb: every value (active voxels and tiles) in [0, 1], ~1 inside, 0 away, the
// 0.5 iso surface exactly phi's c (voxel by voxel), the mesh at 0.5, and where phi < 2c the raw
// field recovered as 2 c density.
// The old grid stored phi itself: values to ~1.7 on this sphere, and c (0.3 for wang) on the surface.
TEST_F(DensityFog, SphereIsFogInUnitRangeWithSurfaceAtHalf) {
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
        const SurfaceResult res = sphere(m);
        const double c = defaultIsoValue(m);  // the iso value the sphere was meshed at
        ASSERT_FALSE(res.mesh.vertices.empty());
        VdbWriteOptions o;
        o.withDensity = true;
        o.densityIso = c;
        writeVdb(res, file("s.vdb"), o);
        const openvdb::FloatGrid::Ptr density = readDensity(file("s.vdb"));
        ASSERT_TRUE(density) << methodName(m);
        EXPECT_EQ(density->getGridClass(), openvdb::GRID_FOG_VOLUME);
        EXPECT_EQ(density->metaValue<std::string>("aniso_density_mapping"), "clamp(phi / (2 * aniso_iso), 0, 1)");

        float lo = 1, hi = 0, rawMax = 0;
        double worstRecovery = 0;
        std::size_t sidesDiffer = 0;  // voxels where density vs 0.5 and phi vs c disagree
        const openvdb::FloatGrid& phi = *res.grids->density;
        for (auto it = density->cbeginValueAll(); it; ++it) {
            lo = std::min(lo, *it);
            hi = std::max(hi, *it);
        }
        for (auto it = phi.cbeginValueOn(); it; ++it) {
            rawMax = std::max(rawMax, *it);
            const float d = density->tree().getValue(it.getCoord());
            if (*it < 2 * c) worstRecovery = std::max(worstRecovery, std::abs(2 * c * d - *it));
            sidesDiffer += (d >= 0.5f) != (*it >= c);
        }
        EXPECT_GE(lo, 0.0f) << methodName(m);
        EXPECT_LE(hi, 1.0f) << methodName(m);
        EXPECT_GT(rawMax, 1.0f) << methodName(m) << ": the raw field should exceed 1 here (else the test shows nothing)";
        EXPECT_GE(density->tree().getValue(openvdb::Coord(0, 0, 0)), 0.99f) << methodName(m);  // the centre
        EXPECT_LE(worstRecovery, 1e-6) << methodName(m);
        EXPECT_EQ(sidesDiffer, 0u) << methodName(m) << ": the 0.5 iso surface of density is not phi's c";

        // The mesh (volumeToMesh's vertices: one a cell, near the iso crossings of its edges) lies
        // at density 0.5 to the mesher's accuracy; the old grid had c there (0.3 for wang).
        const openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sample(*density);
        double worst = 0;
        for (std::size_t i = 0; i < res.mesh.vertices.size(); ++i) {
            const Eigen::Vector3d p = res.mesh.worldVertex(i);
            worst = std::max(worst, std::abs(sample.wsSample(openvdb::Vec3d(p.x(), p.y(), p.z())) - 0.5));
        }
        std::printf("[ density ] %-10s raw max %.3f, fog [%.3f, %.3f], |fog - 0.5| on the mesh <= %.4f\n",
                    methodName(m), rawMax, lo, hi, worst);
        EXPECT_LE(worst, 0.05) << methodName(m);
    }
}

// The mapping itself: monotone, clamped, 0.5 at the iso value; only (0, 1) iso values.
TEST(DensityFogMapping, MonotoneWithHalfAtIso) {
    openvdb::initialize();
    openvdb::FloatGrid phi(0.0f);
    const float values[] = {0.0f, 0.1f, 0.3f, 0.45f, 0.6f, 0.9f, 1.7f};
    for (int i = 0; i < 7; ++i) phi.tree().setValue(openvdb::Coord(i, 0, 0), values[i]);
    const openvdb::FloatGrid::Ptr fog = densityFog(phi, 0.3);
    float last = -1;
    for (int i = 0; i < 7; ++i) {
        const float d = fog->tree().getValue(openvdb::Coord(i, 0, 0));
        EXPECT_GE(d, last);
        EXPECT_FLOAT_EQ(d, std::clamp(values[i] / 0.6f, 0.0f, 1.0f));
        last = d;
    }
    EXPECT_FLOAT_EQ(fog->tree().getValue(openvdb::Coord(2, 0, 0)), 0.5f);
    EXPECT_EQ(fog->tree().getValue(openvdb::Coord(6, 0, 0)), 1.0f);
    EXPECT_EQ(fog->activeVoxelCount(), phi.activeVoxelCount());
    EXPECT_THROW(densityFog(phi, 0.0), std::invalid_argument);
    EXPECT_THROW(densityFog(phi, 1.0), std::invalid_argument);
}

// Every value of the colour field mapped on its own, whatever node holds it: leaf voxels (active
// and inactive), tiles of both internal levels and of the root, active or not; the same
// topology. The values span the clamp's three pieces (negative, linear, above 2c).
TEST(DensityFogMapping, EveryLeafValueAndTileMappedAlike) {
    openvdb::initialize();
    openvdb::FloatGrid phi(0.0f);
    openvdb::FloatTree& tree = phi.tree();
    const float leafValues[] = {-0.2f, 0.05f, 0.3f, 0.59f, 0.8f, 2.5f};
    for (int i = 0; i < 300; ++i)  // scattered voxels in a few leaves
        tree.setValue(openvdb::Coord(i % 13, (i * 7) % 17, (i * 5) % 11), leafValues[i % 6] * (1 + i / 300.0f));
    for (int i = 0; i < 40; ++i)  // inactive voxels with non-background values
        tree.setValueOff(openvdb::Coord(i % 5 + 3, 40, i / 5), leafValues[(i + 1) % 6]);
    tree.addTile(1, openvdb::Coord(512, 0, 0), 0.45f, true);     // an 8^3 tile in a level-1 node
    tree.addTile(1, openvdb::Coord(520, 0, 0), 0.9f, false);     // an inactive one
    tree.addTile(2, openvdb::Coord(0, 4096, 0), 0.2f, true);     // a 128^3 tile in a level-2 node
    tree.addTile(3, openvdb::Coord(8192, 0, 0), 1.4f, true);     // a root tile
    tree.addTile(3, openvdb::Coord(-8192, 0, 0), -0.3f, false);  // an inactive root tile
    const double c = 0.3;
    const float scale = float(0.5 / c);
    const openvdb::FloatGrid::Ptr fog = densityFog(phi, c);
    std::size_t values = 0, depths[5] = {0, 0, 0, 0, 0};
    auto f = fog->cbeginValueAll();
    for (auto p = phi.cbeginValueAll(); p; ++p, ++f, ++values) {
        ASSERT_TRUE(f) << "fewer values in the fog";
        ASSERT_EQ(f.getCoord(), p.getCoord());
        ASSERT_EQ(f.getDepth(), p.getDepth());
        ASSERT_EQ(f.isValueOn(), p.isValueOn());
        ASSERT_EQ(*f, std::clamp(*p * scale, 0.0f, 1.0f)) << p.getCoord() << " depth " << p.getDepth();
        ++depths[std::min<unsigned>(p.getDepth(), 4)];
    }
    EXPECT_FALSE(f) << "more values in the fog";
    for (unsigned d = 0; d < 4; ++d) EXPECT_GT(depths[d], 0u) << "no value at depth " << d << ": the test shows nothing";
    EXPECT_EQ(fog->background(), 0.0f);
}
