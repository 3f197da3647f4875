// Solver physics at small resolution: kernel, boundary volumes, Z-order, hydrostatic tank,
// particle conservation, exact frame times.
#include "SphTestUtil.h"

#include "sph/BoundaryParticles.h"
#include "sph/FrameWriter.h"
#include "sph/Kernels.h"
#include "sph/SphErrors.h"
#include "sph/TimeStep.h"
#include "sph/WcsphSolver.h"
#include "sph/ZOrder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <set>

using namespace aniso;
using namespace aniso::sph;

TEST(SphKernel, IntegratesToOneAndGradientMatches) {
    const CubicKernel k(0.04);
    double sum = 0;
    const double dx = 0.001;
    for (double x = -0.04; x <= 0.04; x += dx)
        for (double y = -0.04; y <= 0.04; y += dx)
            for (double z = -0.04; z <= 0.04; z += dx) sum += k.W(std::sqrt(x * x + y * y + z * z));
    EXPECT_NEAR(sum * dx * dx * dx, 1.0, 2e-3);
    const Vec3d r(0.011, -0.007, 0.013);
    const double e = 1e-7;
    for (int a = 0; a < 3; ++a) {
        Vec3d rp = r, rm = r;
        rp[a] += e;
        rm[a] -= e;
        const double fd = (k.W(rp.norm()) - k.W(rm.norm())) / (2 * e);
        EXPECT_NEAR(k.gradW(r, r.norm())[a], fd, 1e-6 * std::abs(fd) + 1e-3);
    }
}

TEST(SphBoundary, AkinciVolumeOfAFlatWall) {
    // Inside a thick flat wall of spacing d, V_b ~ d^3 (exactly 1 / lattice sum).
    const double r = 0.01;
    const Box big{Vec3d(0, 0, 0), Vec3d(0.4, 0.4, 0.4)};
    const auto p = sampleSolidBox(big, r, 100);
    const auto v = akinciVolumes(p, CubicKernel(4 * r));
    // A particle in the middle has a full neighbourhood; one at a corner has a larger volume.
    std::size_t mid = 0, corner = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if ((p[i] - Vec3d(0.21, 0.21, 0.21)).norm() < 1e-9) mid = i;
        if ((p[i] - Vec3d(0.01, 0.01, 0.01)).norm() < 1e-9) corner = i;
    }
    EXPECT_NEAR(v[mid], std::pow(2 * r, 3), 0.02 * std::pow(2 * r, 3));
    EXPECT_GT(v[corner], 1.5 * v[mid]);
}

TEST(SphZOrder, PermutationIsCompleteAndLocal) {
    std::vector<Vec3d> x;
    for (int k = 7; k >= 0; --k)
        for (int j = 7; j >= 0; --j)
            for (int i = 7; i >= 0; --i) x.emplace_back(i, j, k);
    const auto perm = zOrderPermutation(x, 1.0);
    std::set<std::uint32_t> all(perm.begin(), perm.end());
    EXPECT_EQ(all.size(), x.size());
    // The first 8 entries form the 2x2x2 block at the origin.
    for (int s = 0; s < 8; ++s) EXPECT_LE(x[perm[s]].maxCoeff(), 1.0);
    EXPECT_EQ(mortonCode(1, 0, 0), 1u);
    EXPECT_EQ(mortonCode(0, 1, 0), 2u);
    EXPECT_EQ(mortonCode(0, 0, 1), 4u);
}

TEST(SphTimeStep, Conditions) {
    TimeStepInput in;
    in.spacing = 0.02;
    in.support = 0.04;
    in.speedOfSound = 20;
    in.viscosity = 0.02;
    in.maxSpeed = 0;
    EXPECT_STREQ(adaptiveTimeStep(in).limitedBy, "cfl");
    EXPECT_NEAR(adaptiveTimeStep(in).dt, 0.4 * 0.02 / 20, 1e-15);
    in.maxAccel = 1e6;
    EXPECT_STREQ(adaptiveTimeStep(in).limitedBy, "force");
    in.maxAccel = 0;
    in.viscosity = 10;
    EXPECT_STREQ(adaptiveTimeStep(in).limitedBy, "viscosity");
}

// Hydrostatic tank: 0.2 m of water in a 0.2 x 0.32 x 0.2 m tank, r = 1 cm (1,000 particles),
// settled for 1 s, then measured after every step for 0.5 s and averaged over time (weakly
// compressible SPH carries acoustic pressure noise of a few kPa at c = 20 m/s; the mean is the
// hydrostatic state). Density: mean over particles at least one kernel support h below the free
// surface (full neighbourhoods), within 1% of rho0. Pressure at the bottom: a least-squares line
// p(y) through the pressures of the particles at least h from the floor, the side walls and
// the free surface (full fluid neighbourhoods), extrapolated to the floor y = 0, against rho0 g H,
// with H = N m / (rho0 A) the height of the water at rest density; within 5%. (Akinci's boundary
// term makes the first fluid layer carry extra pressure; that layer's raw mean is printed too.)
// ANISO_SPH_REPORT_RADIUS=0.005 runs the same check at a finer radius for docs/sph_validation.md.
TEST(SphPhysics, HydrostaticTank) {
    const char* env = std::getenv("ANISO_SPH_REPORT_RADIUS");
    const double radius = env ? std::atof(env) : 0.01;
    SceneConfig s = sphtest::tankScene(Vec3d(0.2, 0.32, 0.2), Vec3d(0.2, 0.2, 0.2), radius);
    s.viscosity = 0.05;
    WcsphSolver solver(s);
    const std::size_t n = solver.fluidCount();
    if (!env) {
        ASSERT_EQ(n, 1000u);
    }
    solver.advanceTo(1.0);
    const double rho0 = s.restDensity, g = 9.81, h = 4 * s.particleRadius, d = 2 * s.particleRadius;
    const double A = 0.2 * 0.2;
    const double H = double(n) * solver.particleMass() / (rho0 * A);
    double sumRho = 0, sumP = 0, sumY = 0, sumAll = 0, sumSpeed = 0;
    long nRho = 0, nP = 0, samples = 0;
    double sy = 0, syy = 0, sp = 0, syp = 0;
    long nFit = 0;
    while (solver.time() < 1.5) {
        solver.step(1.5);
        solver.updateDensities();
        const auto& x = solver.positions();
        const auto& rho = solver.densities();
        const auto& p = solver.pressures();
        double ymin = 1e9;
        for (const auto& xi : x) ymin = std::min(ymin, xi.y());
        for (std::size_t i = 0; i < n; ++i) {
            sumAll += rho[i];
            sumSpeed += solver.velocities()[i].norm();
            if (x[i].y() < H - h) { sumRho += rho[i]; ++nRho; }
            if (x[i].y() < ymin + 0.5 * d) { sumP += p[i]; sumY += x[i].y(); ++nP; }
            const bool awayFromSides = x[i].x() > h && x[i].x() < 0.2 - h && x[i].z() > h && x[i].z() < 0.2 - h;
            if (awayFromSides && x[i].y() > h && x[i].y() < H - h) {
                sy += x[i].y(); syy += x[i].y() * x[i].y(); sp += p[i]; syp += x[i].y() * p[i]; ++nFit;
            }
        }
        ++samples;
    }
    const double meanRho = sumRho / double(nRho);
    const double pBottom = sumP / double(nP), yBottom = sumY / double(nP);
    const double slope = (double(nFit) * syp - sy * sp) / (double(nFit) * syy - sy * sy);
    const double p0 = (sp - slope * sy) / double(nFit);  // fitted pressure at y = 0
    const double pExpected = rho0 * g * H;
    const double densityError = (meanRho - rho0) / rho0;
    const double pressureError = (p0 - pExpected) / pExpected;
    const double meanSpeed = sumSpeed / double(samples * n);
    std::printf("[hydrostatic] N %zu, H %.4f m, %ld samples: interior mean density %.2f kg/m^3 (error %+.3f%%), "
                "all-particle mean %.2f; fitted floor pressure %.1f Pa vs rho0 g H %.1f Pa (error %+.2f%%), "
                "gradient %.1f Pa/m vs %.1f; raw bottom layer (y %.4f m) %.1f Pa vs rho0 g (H - y) %.1f Pa; "
                "mean speed %.4f m/s\n",
                n, H, samples, meanRho, 100 * densityError, sumAll / double(samples * n), p0, pExpected,
                100 * pressureError, -slope, rho0 * g, yBottom, pBottom, rho0 * g * (H - yBottom), meanSpeed);
    EXPECT_LT(std::abs(densityError), 0.01);
    EXPECT_LT(std::abs(pressureError), 0.05);
    EXPECT_LT(meanSpeed, 0.05);  // at rest up to acoustic jitter
}

// A coarse dam break for 1 s: the particle count and the ids stay, and every particle stays
// inside the container.
TEST(SphPhysics, DamBreakConservesParticlesInsideDomain) {
    SceneConfig s = sphtest::tankScene(Vec3d(0.8, 0.4, 0.2), Vec3d(0.2, 0.3, 0.2), 0.0125);
    WcsphSolver solver(s);
    const std::size_t n = solver.fluidCount();
    std::vector<std::int64_t> ids0 = solver.ids();
    std::sort(ids0.begin(), ids0.end());
    std::size_t clamped = 0;
    for (int f = 2; f <= 26; ++f) {
        while (solver.time() < frameTime(f, s.fps)) clamped += solver.step(frameTime(f, s.fps)).clamped;
        ASSERT_EQ(solver.fluidCount(), n);
        for (const auto& x : solver.positions()) {
            ASSERT_TRUE((x.array() >= s.container.min.array()).all() && (x.array() <= s.container.max.array()).all())
                << x.transpose() << " at frame " << f;
        }
    }
    std::vector<std::int64_t> ids = solver.ids();
    std::sort(ids.begin(), ids.end());
    EXPECT_EQ(ids, ids0);
    double xmax = 0;
    for (const auto& x : solver.positions()) xmax = std::max(xmax, x.x());
    EXPECT_GT(xmax, 0.7);  // the front reached the far wall
    std::printf("[dam break] %zu particles, %lld steps, %zu position clamps at walls in 1 s\n", n,
                (long long)solver.steps(), clamped);
    EXPECT_EQ(clamped, 0u);  // no particle reached a wall face: the last-resort clamp never acted
}

TEST(SphPhysics, FrameTimesExact) {
    SceneConfig s = sphtest::tankScene(Vec3d(0.2, 0.2, 0.2), Vec3d(0.1, 0.1, 0.1), 0.0125);
    s.fps = 30;  // 1/30 is not a binary fraction
    WcsphSolver solver(s);
    for (int f = 2; f <= 8; ++f) {
        solver.advanceTo(frameTime(f, s.fps));
        EXPECT_EQ(solver.time(), double(f - 1) / 30.0);
    }
}

TEST(SphPhysics, BlowUpIsReported) {
    SceneConfig s = sphtest::tankScene(Vec3d(0.4, 0.3, 0.1), Vec3d(0.1, 0.25, 0.1), 0.0125);
    s.speedOfSound = 0.2;  // far below the speed the fluid reaches
    WcsphSolver solver(s);
    try {
        solver.advanceTo(1.0);
        FAIL() << "no blow-up";
    } catch (const SimulationError& e) {
        EXPECT_NE(std::string(e.what()).find("blew up"), std::string::npos) << e.what();
    }
}
