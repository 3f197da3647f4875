// Motion blur: `v` on the band and per-vertex velocities against known flows (translation,
// rigid rotation), against a brute-force Shepard sum, and their invariances (thread count,
// particle order, distance from the origin).
#include "support/Lattice.h"
#include "core/CubicSpline.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/SurfacePipeline.h"
#include "io/MeshWriter.h"
#include "vdb/VelocityField.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>

using namespace aniso;

namespace {

constexpr double kRadius = 0.025;

/// A sphere of particles (lattice points within 8 spacings), its surface reconstructed with
/// the default settings: a band and a mesh to sample velocities on.
struct SphereCase {
    ParticleFrame frame;
    ResolvedSettings settings;
    SurfaceResult surface;
};

SphereCase sphereCase(const Vec3d& offset = Vec3d::Zero()) {
    SphereCase c;
    const double d = 2 * kRadius;
    c.frame = shapes::latticeFrame(kRadius, 9, [&](const Vec3d& p) { return p.norm() <= 8 * d; }, offset);
    SurfaceSettings s;
    c.settings = resolveSettings(s, kRadius);
    StageTimer t;
    c.surface = reconstructSurface(c.frame, c.settings, t);
    return c;
}

VelocitySampling sampling(const ResolvedSettings& s, int nodeSpacing = 0) {
    VelocitySampling v;
    v.kernelRadius = s.kernelRadius;
    v.voxelSize = s.voxelSize;
    v.nodeSpacingVoxels = nodeSpacing;
    return v;
}

SurfaceVelocity velocities(const SphereCase& c, int nodeSpacing = 0) {
    return interpolateVelocities(c.frame, sampling(c.settings, nodeSpacing), c.surface.grids->surface.get(),
                                 c.surface.mesh.vertices);
}

Vec3d worldOf(const openvdb::Coord& ijk, double voxel) { return Vec3d(ijk.x(), ijk.y(), ijk.z()) * voxel; }

/// Rigid rotation about the axis through `centre`: omega x (x - centre), world units / s.
Vec3d rotation(const Vec3d& x, const Vec3d& centre) { return Vec3d(0.5, -1.0, 2.0).cross(x - centre); }

/// Shepard sum over every particle (the definition with s = 1 at a node), in double.
Vec3d bruteForceShepard(const ParticleFrame& f, const Vec3d& x, double h) {
    Vec3d s = Vec3d::Zero();
    double w = 0;
    for (std::size_t j = 0; j < f.size(); ++j) {
        const double wj = splineShape((f.position[j] - x).norm() / h);
        s += wj * f.velocity[j].cast<double>();
        w += wj;
    }
    return w > 0 ? Vec3d(s / w) : Vec3d::Zero();
}

void expectIdentical(const SurfaceVelocity& a, const SurfaceVelocity& b) {
    ASSERT_EQ(a.vertices.size(), b.vertices.size());
    EXPECT_EQ(0, std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vec3f)));
    ASSERT_EQ(a.band->activeVoxelCount(), b.band->activeVoxelCount());
    auto acc = b.band->getConstAccessor();
    std::size_t differ = 0;
    for (auto it = a.band->cbeginValueOn(); it; ++it)
        if (std::memcmp(&*it, &acc.getValue(it.getCoord()), sizeof(openvdb::Vec3s)) != 0 || !acc.isValueOn(it.getCoord()))
            ++differ;
    EXPECT_EQ(differ, 0u);
}

}  // namespace

TEST(Velocity, TranslatingBlockCarriesItsVelocity) {
    const double r = kRadius;
    ParticleFrame f = shapes::latticeFrame(r, 6, [](const Vec3d& p) { return p.cwiseAbs().maxCoeff() <= 0.25; });
    const Vec3f v0(1.5f, -0.25f, 3.1f);  // world units per second
    f.velocity.assign(f.size(), v0);
    SurfaceSettings s;
    StageTimer t;
    const SurfaceResult res = reconstructSurface(f, resolveSettings(s, r), t);
    ASSERT_TRUE(res.grids->velocity);
    EXPECT_EQ(res.grids->velocity->activeVoxelCount(), res.grids->surface->activeVoxelCount());
    EXPECT_EQ(res.grids->velocity->getName(), "v");
    // Exact: S = v0 W to double rounding, far below half a float ulp of v0.
    for (auto it = res.grids->velocity->cbeginValueOn(); it; ++it)
        ASSERT_EQ(*it, openvdb::Vec3s(v0.x(), v0.y(), v0.z())) << it.getCoord();
    ASSERT_EQ(res.mesh.velocities.size(), res.mesh.vertices.size());
    for (const auto& u : res.mesh.velocities) ASSERT_EQ(u, v0);

    // The .vdb carries `v`; the PLY carries vx vy vz.
    const auto dir = std::filesystem::temp_directory_path() / ("aniso_velocity_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    writeVdb(res, (dir / "a.vdb").string(), VdbWriteOptions{});
    openvdb::io::File file((dir / "a.vdb").string());
    file.open();
    EXPECT_TRUE(file.hasGrid("v"));
    EXPECT_TRUE(file.hasGrid("surface"));
    file.close();
    writePly(res.mesh, (dir / "a.ply").string());
    std::ifstream in(dir / "a.ply", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(bytes.find("property float vx"), std::string::npos);
    const std::size_t body = bytes.find("end_header\n") + 11;
    EXPECT_EQ(bytes.size() - body, res.mesh.vertices.size() * 9 * 4 + res.mesh.triangles.size() * 13);
    float first[9];
    std::memcpy(first, bytes.data() + body, sizeof first);
    EXPECT_EQ(first[6], v0.x());
    EXPECT_EQ(first[8], v0.z());
    std::filesystem::remove_all(dir);
}

TEST(Velocity, NoVelocityNoGrid) {
    const double r = kRadius;
    const ParticleFrame f = shapes::paperCube(r);
    SurfaceSettings s;
    StageTimer t;
    const SurfaceResult res = reconstructSurface(f, resolveSettings(s, r), t);
    EXPECT_FALSE(res.grids->velocity);
    EXPECT_TRUE(res.mesh.velocities.empty());
}

// With nodes at every voxel (s = 1) the band holds the per-voxel Shepard sum itself.
TEST(Velocity, NodesAtVoxelsGiveTheShepardSum) {
    SphereCase c = sphereCase();
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-2.0f, 2.0f);
    for (std::size_t i = 0; i < c.frame.size(); ++i) c.frame.velocity.emplace_back(u(rng), u(rng), u(rng));
    const SurfaceVelocity v = velocities(c, 1);
    std::size_t checked = 0;
    for (auto it = v.band->cbeginValueOn(); it; ++it) {
        if (++checked % 37) continue;  // a sample of the band: the reference is O(particles) a voxel
        const Vec3d ref = bruteForceShepard(c.frame, worldOf(it.getCoord(), c.settings.voxelSize), c.settings.kernelRadius);
        for (int a = 0; a < 3; ++a) ASSERT_NEAR((*it)[a], ref[a], 1e-6) << it.getCoord();
    }
    EXPECT_GT(checked, 1000u);
}

// A rigid rotation: v = omega x (xbar - centre), xbar the kernel-weighted mean position, which
// velocities equal to the positions return; |xbar - x| is bounded by the reach, and within
// 1.5 r of the mesh's vertices.
TEST(Velocity, RigidRotation) {
    SphereCase c = sphereCase();
    const Vec3d centre(0.01, -0.02, 0.005);
    ParticleFrame meanOf = c.frame;  // v_j = x_j: v(x) = xbar(x)
    for (std::size_t i = 0; i < c.frame.size(); ++i) {
        c.frame.velocity.push_back(rotation(c.frame.position[i], centre).cast<float>());
        meanOf.velocity.push_back(c.frame.position[i].cast<float>());
    }
    const double omega = Vec3d(0.5, -1.0, 2.0).norm(), voxel = c.settings.voxelSize, h = c.settings.kernelRadius;
    const int s = velocityNodeSpacing(sampling(c.settings));
    EXPECT_EQ(s, 2);  // h = 4 r = 8 voxels
    // |v - omega x (x - c)| / (|omega| r)
    auto rotationError = [&](const auto& got, const auto& x) {
        const Vec3d g(got[0], got[1], got[2]), p(x[0], x[1], x[2]);
        return (g - rotation(p, centre)).norm() / (omega * kRadius);
    };
    const SurfaceVelocity v = velocities(c);
    const SurfaceVelocity xbar = interpolateVelocities(meanOf, sampling(c.settings), c.surface.grids->surface.get(),
                                                       c.surface.mesh.vertices);
    const double reach = h + std::sqrt(3.0) * s * voxel;
    auto xbarAcc = xbar.band->getConstAccessor();
    double worstBand = 0;
    for (auto it = v.band->cbeginValueOn(); it; ++it) {
        const Vec3d x = worldOf(it.getCoord(), voxel);
        const openvdb::Vec3s m = xbarAcc.getValue(it.getCoord());
        const Vec3d mean(m.x(), m.y(), m.z()), got((*it).x(), (*it).y(), (*it).z());
        ASSERT_LT((got - rotation(mean, centre)).norm(), 1e-6) << it.getCoord();  // linear in v_j
        ASSERT_LT((mean - x).norm(), reach);
        worstBand = std::max(worstBand, rotationError(*it, x));
    }
    double worstVertex = 0;
    for (std::size_t i = 0; i < v.vertices.size(); ++i) {
        ASSERT_LT((v.vertices[i].cast<double>() - rotation(xbar.vertices[i].cast<double>(), centre)).norm(), 1e-6);
        worstVertex = std::max(worstVertex, rotationError(v.vertices[i], c.surface.mesh.vertices[i]));
    }
    // The node lattice costs no accuracy against nodes at every voxel (the per-voxel Shepard
    // sum): 2.44 r on the band and 1.34 r on the mesh, against 2.45 r and 1.32 r.
    const SurfaceVelocity perVoxel = velocities(c, 1);
    double worstBandPerVoxel = 0, worstVertexPerVoxel = 0;
    for (auto it = perVoxel.band->cbeginValueOn(); it; ++it)
        worstBandPerVoxel = std::max(worstBandPerVoxel, rotationError(Vec3f((*it).x(), (*it).y(), (*it).z()),
                                                                      worldOf(it.getCoord(), voxel).cast<float>()));
    for (std::size_t i = 0; i < v.vertices.size(); ++i)
        worstVertexPerVoxel = std::max(worstVertexPerVoxel, rotationError(perVoxel.vertices[i], c.surface.mesh.vertices[i]));
    EXPECT_LT(worstVertex, 1.5);
    EXPECT_LT(worstBand, worstBandPerVoxel + 0.05);
    EXPECT_LT(worstVertex, worstVertexPerVoxel + 0.05);
    EXPECT_LT(worstBand, reach / kRadius);
}

TEST(Velocity, ConvexCombinationOfParticleVelocities) {
    SphereCase c = sphereCase();
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const float big = 0.5f * std::numeric_limits<float>::max();  // no overflow, no NaN from finite inputs
    for (std::size_t i = 0; i < c.frame.size(); ++i) c.frame.velocity.emplace_back(big * u(rng), u(rng), 1e-30f * u(rng));
    Vec3f lo = Vec3f::Constant(INFINITY), hi = Vec3f::Constant(-INFINITY);
    for (const auto& v : c.frame.velocity) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    const SurfaceVelocity v = velocities(c);
    auto inside = [&](const Vec3f& x) {
        return x.allFinite() && (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
    };
    for (auto it = v.band->cbeginValueOn(); it; ++it) ASSERT_TRUE(inside(Vec3f((*it).x(), (*it).y(), (*it).z())));
    for (const auto& x : v.vertices) ASSERT_TRUE(inside(x));
}

// One particle: v is its velocity within h - sqrt(3) s voxels and zero beyond h + sqrt(3) s.
TEST(Velocity, ZeroBeyondReach) {
    ParticleFrame f;
    f.position.emplace_back(0.013, -0.004, 0.021);
    const Vec3f v0(1.0f, 2.0f, -3.0f);
    f.velocity.push_back(v0);
    VelocitySampling s;
    s.kernelRadius = 0.1;
    s.voxelSize = 0.0125;
    const int spacing = velocityNodeSpacing(s);
    const double inner = s.kernelRadius - std::sqrt(3.0) * spacing * s.voxelSize,
                 outer = s.kernelRadius + std::sqrt(3.0) * spacing * s.voxelSize;
    auto band = openvdb::FloatGrid::create(0.0f);
    band->setTransform(surfaceTransform(s.voxelSize));
    std::vector<Vec3f> vertices;
    for (int i = -20; i <= 20; ++i)
        for (int j = -20; j <= 20; ++j)
            for (int k = -20; k <= 20; k += 5) {
                band->tree().setValueOn(openvdb::Coord(i, j, k), 1.0f);
                vertices.push_back((Vec3d(i, j, k) * s.voxelSize + Vec3d(0.003, 0.001, -0.002)).cast<float>());
            }
    const SurfaceVelocity v = interpolateVelocities(f, s, band.get(), vertices);
    std::size_t inside = 0, outside = 0;
    auto check = [&](const Vec3d& x, const Vec3f& got) {
        const double d = (x - f.position[0]).norm();
        if (d < inner) {
            ++inside;
            ASSERT_EQ(got, v0);
        }
        if (d > outer) {
            ++outside;
            ASSERT_EQ(got, Vec3f::Zero());
        }
        ASSERT_TRUE(got == v0 || got == Vec3f::Zero());
    };
    for (auto it = v.band->cbeginValueOn(); it; ++it)
        check(worldOf(it.getCoord(), s.voxelSize), Vec3f((*it).x(), (*it).y(), (*it).z()));
    for (std::size_t i = 0; i < vertices.size(); ++i) check(vertices[i].cast<double>(), v.vertices[i]);
    EXPECT_GT(inside, 100u);
    EXPECT_GT(outside, 100u);
}

TEST(Velocity, ThreadCountAndParticleOrderGiveIdenticalVelocities) {
    SphereCase c = sphereCase();
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-2.0f, 2.0f);
    for (std::size_t i = 0; i < c.frame.size(); ++i) c.frame.velocity.emplace_back(u(rng), u(rng), u(rng));
    SurfaceVelocity one, two;
    {
        tbb::global_control g(tbb::global_control::max_allowed_parallelism, 1);
        one = velocities(c);
    }
    {
        tbb::global_control g(tbb::global_control::max_allowed_parallelism, 2);
        two = velocities(c);
    }
    expectIdentical(one, two);

    SphereCase shuffled = c;
    std::vector<std::size_t> order(c.frame.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t i = 0; i < order.size(); ++i) {
        shuffled.frame.position[i] = c.frame.position[order[i]];
        shuffled.frame.velocity[i] = c.frame.velocity[order[i]];
    }
    expectIdentical(one, velocities(shuffled));
}

// Far from the origin (an offset of about 2^20 voxels, a multiple of the node spacing): the same
// velocities at the same relative places.
TEST(Velocity, FarFromTheOriginGivesTheSameVelocities) {
    SphereCase near = sphereCase();
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-2.0f, 2.0f);
    for (std::size_t i = 0; i < near.frame.size(); ++i) near.frame.velocity.emplace_back(u(rng), u(rng), u(rng));
    const double voxel = near.settings.voxelSize;
    const openvdb::Coord shift(1 << 20, -(1 << 19), 3 << 18);  // voxels, multiples of any spacing <= 2^18
    ParticleFrame far = near.frame;
    for (auto& p : far.position) p += Vec3d(shift.x(), shift.y(), shift.z()) * voxel;
    auto band = near.surface.grids->surface->deepCopy();
    openvdb::FloatGrid::Ptr farBand = openvdb::FloatGrid::create(0.0f);
    farBand->setTransform(band->transform().copy());
    for (auto it = band->cbeginValueOn(); it; ++it) farBand->tree().setValueOn(it.getCoord() + shift, *it);
    const SurfaceVelocity a = interpolateVelocities(near.frame, sampling(near.settings), band.get(), {});
    const SurfaceVelocity b = interpolateVelocities(far, sampling(near.settings), farBand.get(), {});
    auto acc = b.band->getConstAccessor();
    ASSERT_EQ(a.band->activeVoxelCount(), b.band->activeVoxelCount());
    for (auto it = a.band->cbeginValueOn(); it; ++it)
        ASSERT_LT((*it - acc.getValue(it.getCoord() + shift)).length(), 1e-5f) << it.getCoord();
}
