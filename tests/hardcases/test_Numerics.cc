// Hard cases of stages 1-4 (no OpenVDB): rank-deficient and degenerate neighbourhoods, dense
// clumps, eigen-solvers on nearly equal eigenvalues, continuity of the field, tiny and huge scales.
#include "core/NeighbourGrid.h"
#include "core/ResourceUsage.h"
#include "support/Lattice.h"
#include "surface/AnisotropicKernel.h"
#include "surface/Classification.h"
#include "core/CubicSpline.h"
#include "surface/FieldSplats.h"
#include "surface/NeighbourhoodStats.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

using namespace aniso;

namespace {

constexpr double kR = 0.025;

ResolvedSettings settings(SurfaceMethod m = SurfaceMethod::Wang, double r = kR,
                          EigenSolver e = EigenSolver::Iterative) {
    SurfaceSettings s;
    s.method = m;
    s.eigenSolver = e;
    // The voxel plays no part in stages 1-4; keep it above OpenVDB's smallest (1.44e-5) at r = 1e-5.
    s.voxelSize = Length{std::max(0.5 * r, 1e-4), false};
    return resolveSettings(s, r);
}

std::vector<NeighbourhoodStats> statsOf(const ParticleFrame& f, const ResolvedSettings& s) {
    NeighbourGrid grid(f.position, std::max(s.neighbourRadius, s.kernelRadius));
    StatsOptions o;
    o.neighbourRadius = s.neighbourRadius;
    o.kernelRadius = s.kernelRadius;
    o.lambda = s.lambda;
    o.eigenSolver = s.eigenSolver;
    return computeNeighbourhoodStats(particleVolumes(f, s), grid, o);
}

FieldSplats splatsOf(const ParticleFrame& f, const ResolvedSettings& s) {
    StageTimer t;
    return buildFieldSplats(f, s, t);
}

bool finiteSplats(const FieldSplats& fs) {
    for (const Splat& s : fs.splats)
        if (!s.centre.allFinite() || !s.g.allFinite() || !s.halfExtent.allFinite() || !std::isfinite(s.amplitude) ||
            !(s.amplitude >= 0))
            return false;
    return true;
}

ParticleFrame frameOf(std::vector<Vec3d> p, double r = kR) {
    ParticleFrame f;
    f.particle_radius = r;
    f.position = std::move(p);
    return f;
}

}  // namespace

// ---- rank-deficient covariances: clamped as docs/method.md stage 2 says ----------------------

// A sheet one particle thick: s3 = 0 exactly; t3 is clamped to s1 / k_r, det T = 1.
TEST(HardNumerics, SheetCovarianceIsRank2AndClamped) {
    std::vector<Vec3d> p;
    for (int i = -10; i <= 10; ++i)
        for (int j = -10; j <= 10; ++j) p.emplace_back(i * 2 * kR, j * 2 * kR, 0.0);
    const ParticleFrame f = frameOf(p);
    const ResolvedSettings s = settings();
    const auto st = statsOf(f, s);
    const std::size_t centre = p.size() / 2;  // (0, 0, 0)
    ASSERT_TRUE(p[centre].isZero());
    EXPECT_GT(st[centre].neighboursL, s.nEps);
    EXPECT_NEAR(st[centre].eigenvalues[2], 0.0, 1e-12 * st[centre].eigenvalues[0]);
    EXPECT_NEAR(st[centre].eigenvalues[0], st[centre].eigenvalues[1], 1e-9 * st[centre].eigenvalues[0]);
    const Eigen::Vector3d t = kernelStretch(st[centre], s);
    ASSERT_TRUE(t.allFinite());
    EXPECT_NEAR(t[2] / t[0], 1.0 / s.kr, 1e-12);
    EXPECT_NEAR(t.prod(), 1.0, 1e-12);
    EXPECT_NEAR(std::fabs(st[centre].eigenvectors.col(2).z()), 1.0, 1e-9);  // thin axis = normal
    const auto near = classifyParticles(st, s.eta, s.nEps);
    for (auto v : near) EXPECT_EQ(v, 1);  // every particle of a sheet is near-surface
    for (SurfaceMethod m : {SurfaceMethod::Wang, SurfaceMethod::YuTurk, SurfaceMethod::Isotropic})
        EXPECT_TRUE(finiteSplats(splatsOf(f, settings(m)))) << methodName(m);
}

// A line of particles: s2 = s3 = 0; both clamped to s1 / k_r.
TEST(HardNumerics, LineCovarianceIsRank1AndClamped) {
    std::vector<Vec3d> p;
    for (int i = 0; i < 40; ++i) p.emplace_back(i * 2 * kR, 0.0, 0.0);
    ResolvedSettings s = settings();
    s.nEps = 4;  // a line has at most 2 l / d = 8 neighbours: lower N_eps to reach the kernel
    const auto st = statsOf(frameOf(p), s);
    const NeighbourhoodStats& mid = st[20];
    EXPECT_GE(mid.neighboursL, 6);  // 2, 4, 6 r on each side (8 r = l: in or out by rounding)
    EXPECT_LE(mid.neighboursL, 8);
    EXPECT_LE(mid.eigenvalues[1], 1e-12 * mid.eigenvalues[0]);
    const Eigen::Vector3d t = kernelStretch(mid, s);
    ASSERT_TRUE(t.allFinite());
    EXPECT_NEAR(t[1] / t[0], 1.0 / s.kr, 1e-12);
    EXPECT_NEAR(t[2] / t[0], 1.0 / s.kr, 1e-12);
    EXPECT_NEAR(t.prod(), 1.0, 1e-12);
    const KernelMatrix k = yuTurkKernel(mid, s);
    EXPECT_TRUE(k.g.allFinite() && std::isfinite(k.det) && k.halfExtent.allFinite());
}

// Stage 2 on degenerate spectra given directly: never a NaN or an infinity.
TEST(HardNumerics, KernelStretchOfDegenerateSpectraIsFinite) {
    const ResolvedSettings s = settings();
    const double cases[][3] = {
        {1e-200, 1e-201, 0},  // spread far below the spacing: t1 t2 t3 underflowed to 0 before
        {1e-300, 0, 0},      {1e300, 1e300, 1e300}, {1e-320, 1e-320, 1e-320},  // denormal
        {1, 1, 1},           {1, 0, 0},             {0, 0, 0},
    };
    for (const auto& c : cases) {
        NeighbourhoodStats st;
        st.eigenvalues = Eigen::Vector3d(c[0], c[1], c[2]);
        st.neighboursL = 30;
        const Eigen::Vector3d t = kernelStretch(st, s);
        ASSERT_TRUE(t.allFinite()) << c[0] << " " << c[1] << " " << c[2];
        EXPECT_GT(t.minCoeff(), 0);
        EXPECT_NEAR(t.prod(), c[0] > 0 ? 1.0 : s.kn * s.kn * s.kn, 1e-9);
        const KernelMatrix k = wangKernel(st, s);
        EXPECT_TRUE(k.g.allFinite() && std::isfinite(k.det));
    }
    NeighbourhoodStats bad;
    bad.eigenvalues = Eigen::Vector3d(INFINITY, 1, 1);
    bad.neighboursL = 30;
    EXPECT_TRUE(kernelStretch(bad, s).allFinite());
}

// ---- few neighbours: isotropic fallback T = k_n I ---------------------------------------------

TEST(HardNumerics, IsolatedPairAndSmallClusterFallBackToIsotropic) {
    const ResolvedSettings s = settings();
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-2 * kR, 2 * kR);
    std::vector<Vec3d> cluster;
    for (int i = 0; i < 12; ++i) cluster.emplace_back(u(rng), u(rng), u(rng));
    const std::vector<std::vector<Vec3d>> sets = {
        {Vec3d(0.3, -0.2, 0.1)}, {Vec3d::Zero(), Vec3d(2 * kR, 0, 0)}, cluster};
    for (const auto& p : sets) {
        const auto st = statsOf(frameOf(p), s);
        for (const auto& x : st) {
            EXPECT_LT(x.neighboursL, s.nEps);
            EXPECT_EQ(kernelStretch(x, s), Eigen::Vector3d::Constant(s.kn));
        }
        const FieldSplats fs = splatsOf(frameOf(p), s);
        ASSERT_TRUE(finiteSplats(fs));
        EXPECT_EQ(fs.nearSurface, p.size());
        for (const Splat& sp : fs.splats)  // a sphere of radius k_n h = 2 r
            EXPECT_NEAR(sp.halfExtent.maxCoeff(), float(s.kn * s.kernelRadius), 1e-6f);
    }
}

// ---- coincident duplicates and a dense clump --------------------------------------------------

// Many particles at one position: C = 0, s1 = 0, so the isotropic fallback; no division by zero.
TEST(HardNumerics, CoincidentDuplicatesGiveFiniteIsotropicSplats) {
    const ResolvedSettings s = settings();
    std::vector<Vec3d> p(500, Vec3d(1.0, 2.0, 3.0));
    for (int i = 0; i < 500; ++i) p.emplace_back(1.0 + 2 * kR, 2.0, 3.0);  // and a second pile: rank 1
    const auto st = statsOf(frameOf(p), s);
    for (const auto& x : st) {
        EXPECT_TRUE(x.eigenvalues.allFinite() && x.eigenvectors.allFinite() && x.smoothedCentre.allFinite());
        EXPECT_TRUE(kernelStretch(x, s).allFinite());
    }
    for (SurfaceMethod m : {SurfaceMethod::Wang, SurfaceMethod::YuTurk}) {
        EXPECT_TRUE(finiteSplats(splatsOf(frameOf(p), settings(m)))) << methodName(m);
        EXPECT_TRUE(finiteSplats(splatsOf(frameOf(std::vector<Vec3d>(300, Vec3d::Zero())), settings(m))));
    }
}

// 10,000 particles within one spacing: every particle neighbours every other, so stage 1 costs
// N^2 = 1e8 pair visits (the stated bound: time O(sum of neighbour counts), memory O(N));
// nothing else grows with N^2.
TEST(HardNumerics, DenseClumpIsBoundedInTimeAndMemory) {
    const std::vector<Vec3d> p = shapes::uniformClump(10000, 2 * kR, 5);
    const double before = currentMemoryMiB();
    const auto t0 = std::chrono::steady_clock::now();
    const FieldSplats fs = splatsOf(frameOf(p), settings());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double grew = peakMemoryMiB() - before;
    std::printf("[ clump ] 10,000 particles in one spacing: %.2f s, peak memory +%.0f MiB\n", seconds, grew);
    EXPECT_TRUE(finiteSplats(fs));
    EXPECT_EQ(fs.splats.size(), p.size());
    EXPECT_LT(seconds, 60.0);  // ~1 s in Release on 2 cores; generous for sanitizer builds
    EXPECT_LT(grew, 200.0);    // O(N): a few MiB
}

// ---- eigen-solvers on random and adversarial covariances --------------------------------------

namespace {

struct SolverError {
    double reconstruction = 0;  ///< |R S R^T - C| / |C|
    double orthonormality = 0;  ///< |R^T R - I|
    double kernel = 0;          ///< |G - G_exact| / |G_exact| (Yu & Turk's G)
};

SolverError solverError(const Eigen::Matrix3d& rot, const Eigen::Vector3d& ev, EigenSolver solver) {
    const Eigen::Matrix3d c = rot * ev.asDiagonal() * rot.transpose();
    SolverError e;
    Eigen::Vector3d values;
    Eigen::Matrix3d vectors;
    symmetricEigen(c, solver, values, vectors);
    const double norm = std::max(c.norm(), 1e-300);
    e.reconstruction = (vectors * values.asDiagonal() * vectors.transpose() - c).norm() / norm;
    e.orthonormality = (vectors.transpose() * vectors - Eigen::Matrix3d::Identity()).norm();
    ResolvedSettings s = settings();
    NeighbourhoodStats got, exact;
    got.neighboursL = exact.neighboursL = 30;
    got.eigenvalues = values;
    got.eigenvectors = vectors;
    Eigen::Vector3d sorted = ev;
    std::sort(sorted.data(), sorted.data() + 3, std::greater<double>());
    exact.eigenvalues = sorted;
    // the exact eigenvectors sorted the same way
    int order[3] = {0, 1, 2};
    std::sort(order, order + 3, [&](int a, int b) { return ev[a] > ev[b]; });
    for (int k = 0; k < 3; ++k) exact.eigenvectors.col(k) = rot.col(order[k]);
    const Eigen::Matrix3d g = yuTurkKernel(got, s).g, gx = yuTurkKernel(exact, s).g;
    e.kernel = (g - gx).norm() / gx.norm();
    if (!std::isfinite(e.reconstruction) || !std::isfinite(e.kernel)) e.reconstruction = e.kernel = INFINITY;
    return e;
}

}  // namespace

// The default solver (Iterative, Eigen's QL) reconstructs C and gives the exact kernel to 1e-9
// on every case; computeDirect (closed form) is reported for comparison. Measured here: Direct
// loses up to ~1e-6..1e-3 relative accuracy when eigenvalues nearly coincide, so the default stays.
TEST(HardNumerics, EigenSolversOnRandomAndAdversarialCovariances) {
    EXPECT_EQ(SurfaceSettings{}.eigenSolver, EigenSolver::Iterative);
    std::mt19937 rng(11);
    std::vector<Eigen::Vector3d> spectra = {
        {1, 1, 1},           {1, 1 + 1e-12, 1 - 1e-12}, {1, 1 + 1e-8, 1 + 2e-8}, {1, 1, 1e-6},
        {1, 1e-6, 1e-6},     {1, 1, 0},                 {1, 0, 0},               {1e-30, 1e-30, 2e-30},
        {1e30, 1e30, 1e29},  {1, 1 - 1e-4, 1e-9},       {4e-4, 4e-4 * (1 + 1e-10), 1e-4},
    };
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 200; ++i) spectra.emplace_back(u(rng), u(rng), u(rng));
    SolverError worst[2];
    for (const Eigen::Vector3d& ev : spectra)
        for (int r = 0; r < 20; ++r) {
            const Eigen::Matrix3d rot =
                r == 0 ? Eigen::Matrix3d::Identity() : Eigen::Quaterniond(Eigen::Vector4d::Random().normalized()).toRotationMatrix();
            for (int k = 0; k < 2; ++k) {
                const SolverError e = solverError(rot, ev, k == 0 ? EigenSolver::Iterative : EigenSolver::Direct);
                worst[k].reconstruction = std::max(worst[k].reconstruction, e.reconstruction);
                worst[k].orthonormality = std::max(worst[k].orthonormality, e.orthonormality);
                worst[k].kernel = std::max(worst[k].kernel, e.kernel);
            }
        }
    for (int k = 0; k < 2; ++k)
        std::printf("[ eigen ] %-9s worst: reconstruction %.2e, orthonormality %.2e, kernel %.2e\n",
                    k == 0 ? "iterative" : "direct", worst[k].reconstruction, worst[k].orthonormality, worst[k].kernel);
    EXPECT_LT(worst[0].reconstruction, 1e-12);
    EXPECT_LT(worst[0].orthonormality, 1e-12);
    EXPECT_LT(worst[0].kernel, 1e-9);
}

// ---- continuity: an interior particle moved by 1e-6 r changes the field by a tiny amount -------

TEST(HardNumerics, FieldIsContinuousUnderTinyPerturbation) {
    for (double jitter : {0.0, 0.1}) {  // a perfect lattice: exactly equal eigenvalues inside
        ParticleFrame f = shapes::latticeFrame(kR, 4, [](const Vec3d&) { return true; });
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> j(-jitter * kR, jitter * kR);
        for (auto& p : f.position) p += Vec3d(j(rng), j(rng), j(rng));
        const std::size_t centre = f.size() / 2;  // the lattice point (0,0,0), interior
        ParticleFrame g = f;
        g.position[centre] += Vec3d(1e-6 * kR, -0.7e-6 * kR, 0.4e-6 * kR);
        for (SurfaceMethod m : {SurfaceMethod::Wang, SurfaceMethod::YuTurk})
            for (EigenSolver e : {EigenSolver::Iterative, EigenSolver::Direct}) {
                const ResolvedSettings s = settings(m, kR, e);
                const FieldSplats a = splatsOf(f, s), b = splatsOf(g, s);
                double maxDiff = 0, maxField = 0;
                for (int x = -3; x <= 3; ++x)
                    for (int y = -3; y <= 3; ++y)
                        for (int z = -3; z <= 3; ++z) {
                            const Vec3d q = Vec3d(x, y, z) * 0.61 * kR + Vec3d(0.013, 0.007, -0.011) * kR;
                            const double fa = evaluateField(a, q), fb = evaluateField(b, q);
                            maxDiff = std::max(maxDiff, std::fabs(fa - fb));
                            maxField = std::max(maxField, fa);
                        }
                std::printf("[ continuity ] jitter %.1f r %-9s %-9s: max |dphi| %.2e (phi up to %.2f)\n", jitter,
                            methodName(m), e == EigenSolver::Iterative ? "iterative" : "direct", maxDiff, maxField);
                // The kernels are continuous with either solver (measured: 2e-7 both). Wang's
                // interior fill L_i / N_i is not, on a perfect lattice: N_i counts neighbours at
                // |x_j - x_i| < h, and with h = 2 spacings whole shells sit at exactly h, so a
                // 1e-6 r move changes N_i by the rounding of ties (measured 8e-3 in phi ~ 1.4,
                // deep inside where phi >> iso; the surface does not move). Bounded here.
                const bool tie = m == SurfaceMethod::Wang && jitter == 0.0;
                EXPECT_LT(maxDiff, tie ? 2e-2 : 1e-5) << methodName(m) << " jitter " << jitter;
            }
    }
}

// ---- tiny and huge scales: the same splats up to the scale factor ------------------------------

TEST(HardNumerics, TinyAndHugeScalesGiveTheSameSplatsUpToScale) {
    ParticleFrame unit = shapes::paperSphere(1.0);
    std::mt19937 rng(4);  // jittered: no particle on a cell boundary, where rounding picks the cell
    std::uniform_real_distribution<double> j(-0.1, 0.1);
    for (auto& p : unit.position) p += Vec3d(j(rng), j(rng), j(rng));
    for (SurfaceMethod m : {SurfaceMethod::Wang, SurfaceMethod::YuTurk, SurfaceMethod::Isotropic}) {
        const FieldSplats ref = splatsOf(unit, settings(m, 1.0));
        for (double r : {1e-5, 1e3}) {
            ParticleFrame f = unit;
            f.particle_radius = r;
            for (auto& p : f.position) p *= r;
            const FieldSplats fs = splatsOf(f, settings(m, r));
            ASSERT_TRUE(finiteSplats(fs));
            ASSERT_EQ(fs.splats.size(), ref.splats.size());
            EXPECT_EQ(fs.nearSurface, ref.nearSurface);
            for (std::size_t i = 0; i < fs.splats.size(); ++i) {
                const Splat &a = fs.splats[i], &b = ref.splats[i];
                ASSERT_EQ(a.constant, b.constant);
                EXPECT_NEAR((a.centre / r - b.centre).norm(), 0.0, 1e-9);
                EXPECT_NEAR(a.amplitude / b.amplitude, 1.0f, 1e-5f) << methodName(m) << " r " << r;
                EXPECT_LT((a.g * float(r) - b.g).norm(), 1e-5f * b.g.norm());
            }
        }
    }
}
