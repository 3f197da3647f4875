// The splats of every method: counts, volumes, and the field's integral.
#include "surface/FieldSplats.h"
#include "support/Lattice.h"
#include "support/SplatSettings.h"

#include <gtest/gtest.h>

using namespace aniso;

namespace {
ResolvedSettings defaults(SurfaceMethod m, double r) { return shapes::splatSettings(m, r); }
}  // namespace

// A single particle: isotropic fallback, a droplet whose field peaks above the iso value.
TEST(FieldSplats, IsolatedParticleFallsBackToIsotropic) {
    const double r = 0.1;
    ParticleFrame f;
    f.position = {Vec3d(1, 2, 3)};
    for (SurfaceMethod m : {SurfaceMethod::YuTurk, SurfaceMethod::Wang}) {
        StageTimer t;
        const FieldSplats fs = buildFieldSplats(f, defaults(m, r), t);
        ASSERT_EQ(fs.splats.size(), 1u);
        EXPECT_EQ(fs.nearSurface, 1u);
        const Splat& s = fs.splats[0];
        EXPECT_FALSE(s.constant);
        EXPECT_NEAR(s.halfExtent[0], 0.5 * 4 * r, 1e-6);  // k_n h
        EXPECT_GT(evaluateField(fs, f.position[0]), 0.5);
        EXPECT_EQ(evaluateField(fs, f.position[0] + Vec3d(2.1 * r, 0, 0)), 0.0);
    }
}

// Deep inside a block, Wang's interior fill gives about the isotropic colour value (no hollow).
TEST(FieldSplats, WangInteriorFillMatchesIsotropicField) {
    const double r = 0.025;
    const ParticleFrame f = shapes::latticeFrame(r, 8, [](const Vec3d&) { return true; });
    StageTimer t;
    const FieldSplats wang = buildFieldSplats(f, defaults(SurfaceMethod::Wang, r), t);
    const FieldSplats iso = buildFieldSplats(f, defaults(SurfaceMethod::Isotropic, r), t);
    EXPECT_GT(wang.interior, 0u);
    EXPECT_EQ(wang.interior + wang.nearSurface, f.size());
    EXPECT_EQ(iso.nearSurface, f.size());
    const Vec3d centre(0.3 * r, 0.1 * r, 0.7 * r);
    const double a = evaluateField(wang, centre), b = evaluateField(iso, centre);
    EXPECT_NEAR(a, b, 0.35 * b);  // a lattice point has 26 neighbours within h, a generic point ~33
    EXPECT_GT(a, 0.8);
    std::printf("[ field ] centre of a 17^3 block: wang %.4f, isotropic %.4f; %zu interior of %zu\n", a, b,
                wang.interior, f.size());
}

TEST(FieldSplats, VolumesFromMassAndDensity) {
    ParticleFrame f;
    f.position = {Vec3d(0, 0, 0), Vec3d(1, 0, 0)};
    f.mass = {2.0f, -1.0f};
    f.density = {1000.0f, 1000.0f};
    const auto v = particleVolumes(f, defaults(SurfaceMethod::Wang, 0.5));
    EXPECT_DOUBLE_EQ(v[0], 2.0 / 1000.0);
    EXPECT_DOUBLE_EQ(v[1], 1.0);  // invalid mass: (2r)^3
}
