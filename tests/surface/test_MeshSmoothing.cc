// MeshSmoothing.cc against analytic references: noisy spheres and planes get smoother without
// shrinking, a cube keeps its edges sharper with the feature weights than without, boundaries
// stay, and the result depends neither on where the mesh lies nor on the thread count.
#include "surface/MeshSmoothing.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <utility>

using namespace aniso;

namespace {

/// Deterministic noise in [-1, 1] (splitmix64): the same on every standard library.
double noise(std::uint64_t i) {
    std::uint64_t z = i + 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return double(z >> 11) / double(1ull << 52) - 1.0;
}

/// Unit icosphere: the icosahedron, each triangle split in four `levels` times, vertices on the
/// sphere; counter-clockwise seen from outside. 10 * 4^levels + 2 vertices.
TriangleMesh icosphere(int levels) {
    const float t = float((1 + std::sqrt(5.0)) / 2);
    TriangleMesh m;
    m.vertices = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                  {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (auto& v : m.vertices) v.normalize();
    for (int level = 0; level < levels; ++level) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        const auto middle = [&](std::uint32_t a, std::uint32_t b) {
            const auto key = std::minmax(a, b);
            const auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
            return mid[key] = std::uint32_t(m.vertices.size() - 1);
        };
        std::vector<std::array<std::uint32_t, 3>> next;
        for (const auto& [a, b, c] : m.triangles) {
            const std::uint32_t ab = middle(a, b), bc = middle(b, c), ca = middle(c, a);
            next.insert(next.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
        }
        m.triangles = std::move(next);
    }
    return m;
}

/// Sphere of radius R about c, every vertex moved radially by up to +-amplitude.
TriangleMesh noisySphere(int levels, float R, float amplitude, const Eigen::Vector3f& c = Eigen::Vector3f::Zero()) {
    TriangleMesh m = icosphere(levels);
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
        m.vertices[i] = c + m.vertices[i] * (R + amplitude * float(noise(i)));
    computeVertexNormals(m);
    return m;
}

struct Radial {
    double mean = 0, rms = 0;  ///< mean radius; RMS deviation from R
};
Radial radial(const TriangleMesh& m, double R, const Eigen::Vector3d& c = Eigen::Vector3d::Zero()) {
    Radial out;
    for (const auto& v : m.vertices) {
        const double r = (v.cast<double>() - c).norm();
        out.mean += r;
        out.rms += (r - R) * (r - R);
    }
    out.mean /= double(m.vertices.size());
    out.rms = std::sqrt(out.rms / double(m.vertices.size()));
    return out;
}

/// n x n grid of unit squares in the plane z = 0, z noise of +-amplitude; an open patch.
TriangleMesh noisyPlane(int n, float amplitude) {
    TriangleMesh m;
    const auto id = [n](int i, int j) { return std::uint32_t(i * (n + 1) + j); };
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j)
            m.vertices.emplace_back(float(i), float(j), amplitude * float(noise(std::uint64_t(id(i, j)) + 77)));
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    computeVertexNormals(m);
    return m;
}

/// Surface of the cube [0, n]^3 from unit lattice squares (two triangles each), outward.
TriangleMesh cube(int n) {
    TriangleMesh m;
    std::map<std::tuple<int, int, int>, std::uint32_t> index;
    const auto id = [&](int x, int y, int z) {
        const auto key = std::make_tuple(x, y, z);
        const auto it = index.find(key);
        if (it != index.end()) return it->second;
        m.vertices.emplace_back(float(x), float(y), float(z));
        return index[key] = std::uint32_t(m.vertices.size() - 1);
    };
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side <= 1; ++side)
            for (int u = 0; u < n; ++u)
                for (int v = 0; v < n; ++v) {
                    std::array<std::uint32_t, 4> q;
                    const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
                    for (int k = 0; k < 4; ++k) {
                        int p[3];
                        p[axis] = side * n;
                        p[(axis + 1) % 3] = u + du[k];
                        p[(axis + 2) % 3] = v + dv[k];
                        q[k] = id(p[0], p[1], p[2]);
                    }
                    // (axis+1, axis+2, axis) is right-handed: counter-clockwise seen from +axis.
                    if (side == 1) {
                        m.triangles.push_back({q[0], q[1], q[2]});
                        m.triangles.push_back({q[0], q[2], q[3]});
                    } else {
                        m.triangles.push_back({q[0], q[2], q[1]});
                        m.triangles.push_back({q[0], q[3], q[2]});
                    }
                }
    computeVertexNormals(m);
    return m;
}

double signedVolume(const TriangleMesh& m) {
    double v = 0;
    for (const auto& t : m.triangles)
        v += m.vertices[t[0]].cast<double>().dot(m.vertices[t[1]].cast<double>().cross(m.vertices[t[2]].cast<double>()));
    return v / 6;
}

}  // namespace

TEST(MeshSmoothing, RingsOfClosedAndOpenMeshes) {
    const TriangleMesh ico = icosphere(0);
    const VertexRings r = buildVertexRings(ico);
    ASSERT_EQ(r.offsets.size(), 13u);
    for (std::size_t v = 0; v < 12; ++v) {
        EXPECT_EQ(r.offsets[v + 1] - r.offsets[v], 5u) << v;  // the icosahedron's valence
        EXPECT_EQ(r.fixed[v], 0) << v;
    }
    const TriangleMesh plane = noisyPlane(4, 0);
    const VertexRings p = buildVertexRings(plane);
    for (int i = 0; i <= 4; ++i)
        for (int j = 0; j <= 4; ++j) {
            const bool boundary = i == 0 || j == 0 || i == 4 || j == 4;
            EXPECT_EQ(p.fixed[std::size_t(i * 5 + j)], boundary ? 1 : 0) << i << " " << j;
        }
    TriangleMesh bad = ico;
    bad.triangles[0][1] = 12;
    EXPECT_THROW(buildVertexRings(bad), std::out_of_range);
}

TEST(MeshSmoothing, LargeMeshesKeepTriangleOrderAndThreadCountInvariance) {
    // 320,000 triangles: the fans are counted and filled in parallel parts of the vertices (one
    // per thread, each reading every triangle); each fan still in the order of mesh.triangles
    // for any number of parts, and the smoothing bit for bit the same on one thread and on two.
    TriangleMesh plane = noisyPlane(400, 0.2f);
    std::reverse(plane.triangles.begin() + 1000, plane.triangles.end());  // not only row by row
    std::vector<std::vector<std::uint32_t>> expected(plane.vertices.size());
    for (const auto& t : plane.triangles)
        for (std::size_t c = 0; c < 3; ++c) expected[t[c]].push_back(t[(c + 1) % 3]);
    for (const int threads : {1, 2, 3, 5}) {  // 1, 2, 3 and 4 parts of the 160,801 vertices
        VertexRings r;
        tbb::task_arena(threads).execute([&] { r = buildVertexRings(plane); });
        ASSERT_EQ(r.offsets.size(), plane.vertices.size() + 1);
        for (std::size_t v = 0; v < plane.vertices.size(); ++v) {
            const auto begin = r.neighbours.begin();
            ASSERT_EQ(std::vector<std::uint32_t>(begin + r.offsets[v], begin + r.offsets[v + 1]), expected[v])
                << v << ", " << threads << " threads";
        }
    }

    TriangleMesh one = plane, two = plane;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        smoothMesh(one, MeshSmoothingSettings{});
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        smoothMesh(two, MeshSmoothingSettings{});
    }
    EXPECT_EQ(one.vertices, two.vertices);
    EXPECT_EQ(one.normals, two.normals);
    EXPECT_NE(one.vertices, plane.vertices);
}

TEST(MeshSmoothing, FixedVerticesMatchTheDirectedEdgeDefinitionForAnyPartCount) {
    // A large plane (several parts of the vertices) with 3,000 random defects: flipped
    // triangles, duplicated ones, corners moved to random vertices (fans of valence 1 to 12 and
    // more, far apart in memory), degenerate triangles, lone triangles. A vertex is interior when
    // every directed edge v -> a of its corners occurs once and a -> v once, with no degenerate
    // corner; buildVertexRings' flags (SIMD lanes up to valence 8, a loop beyond) are exactly
    // that, for 1 to 4 parts.
    TriangleMesh m = noisyPlane(400, 0.1f);
    const std::uint64_t nv = m.vertices.size();
    for (std::uint64_t i = 0; i < 3000; ++i) {
        const std::size_t t = std::size_t((noise(3 * i) + 1) / 2 * double(m.triangles.size() - 1));
        const std::uint32_t r = std::uint32_t((noise(3 * i + 1) + 1) / 2 * double(nv - 1));
        auto tri = m.triangles[t];
        switch (i % 5) {
            case 0: std::swap(m.triangles[t][1], m.triangles[t][2]); break;
            case 1: m.triangles.push_back(tri); break;
            case 2: m.triangles[t][std::size_t(i / 5 % 3)] = r; break;
            case 3: m.triangles.push_back({tri[0], tri[1], tri[1]}); break;
            default: {
                const std::uint32_t v = std::uint32_t(m.vertices.size());
                for (int k = 0; k < 3; ++k) m.vertices.emplace_back(float(k), float(i), 0.0f);
                m.triangles.push_back({v, v + 1, v + 2});
            }
        }
    }
    std::unordered_map<std::uint64_t, int> directed;
    const auto key = [](std::uint32_t a, std::uint32_t b) { return std::uint64_t(a) << 32 | b; };
    for (const auto& t : m.triangles)
        for (int c = 0; c < 3; ++c) ++directed[key(t[c], t[(c + 1) % 3])];
    std::vector<char> interior(m.vertices.size(), 1), used(m.vertices.size(), 0);
    for (const auto& t : m.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t v = t[c], a = t[(c + 1) % 3], b = t[(c + 2) % 3];
            used[v] = 1;
            if (a == v || b == v || a == b || directed[key(v, a)] != 1 || directed[key(a, v)] != 1) interior[v] = 0;
        }
    int valences[16] = {}, moving = 0;
    for (const int threads : {1, 2, 3, 5}) {
        VertexRings r;
        tbb::task_arena(threads).execute([&] { r = buildVertexRings(m); });
        ASSERT_EQ(r.fixed.size(), m.vertices.size());
        for (std::size_t v = 0; v < m.vertices.size(); ++v) {
            ASSERT_EQ(r.fixed[v], used[v] && interior[v] ? 0 : 1) << v << ", " << threads << " threads";
            if (threads == 1) {
                valences[std::min<std::uint32_t>(15, r.offsets[v + 1] - r.offsets[v])] += !interior[v];
                moving += !r.fixed[v];
            }
        }
    }
    for (int n = 1; n <= 10; ++n) EXPECT_GT(valences[n], 0) << "no fixed vertex of valence " << n;
    EXPECT_GT(moving, 100000);
}

TEST(MeshSmoothing, NoisySphereGetsRounderWithoutShrinking) {
    const float R = 10;
    TriangleMesh m = noisySphere(5, R, 0.2f);  // edges ~0.7, noise +-0.2 (2 % of R)
    const Radial before = radial(m, R);
    const double volumeBefore = signedVolume(m);
    smoothMesh(m, MeshSmoothingSettings{});
    const Radial after = radial(m, R);
    std::printf("[ smoothing ] sphere R %g: radial RMS %.4f -> %.4f, mean radius %.5f -> %.5f\n", R, before.rms,
                after.rms, before.mean, after.mean);
    EXPECT_LT(after.rms, before.rms / 4);
    EXPECT_NEAR(after.mean, R, 0.002 * R);  // measured: -0.1 %
    EXPECT_NEAR(signedVolume(m) / volumeBefore, 1.0, 0.006);
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {  // unit, outward
        EXPECT_NEAR(m.normals[i].norm(), 1.0f, 1e-5f);
        EXPECT_GT(m.normals[i].dot(m.vertices[i].normalized()), 0.95f) << i;
    }
}

TEST(MeshSmoothing, NoisyPlaneGetsFlatterAndItsBoundaryStays) {
    const TriangleMesh in = noisyPlane(40, 0.2f);
    TriangleMesh m = in;
    smoothMesh(m, MeshSmoothingSettings{});
    double before = 0, after = 0;
    int interior = 0;
    for (int i = 0; i <= 40; ++i)
        for (int j = 0; j <= 40; ++j) {
            const std::size_t v = std::size_t(i * 41 + j);
            if (i == 0 || j == 0 || i == 40 || j == 40) {
                EXPECT_EQ(m.vertices[v], in.vertices[v]) << i << " " << j;  // bit for bit
                continue;
            }
            before += double(in.vertices[v].z()) * in.vertices[v].z();
            after += double(m.vertices[v].z()) * m.vertices[v].z();
            ++interior;
        }
    before = std::sqrt(before / interior), after = std::sqrt(after / interior);
    std::printf("[ smoothing ] plane: RMS height %.4f -> %.4f\n", before, after);
    EXPECT_LT(after, before / 3);
    for (const auto& n : m.normals) EXPECT_GT(n.z(), 0.9f);  // still facing +z
}

TEST(MeshSmoothing, NormalsAreThoseOfTheSmoothedVertices) {
    // smoothMesh frees the previous corners of its fans during the passes and computes the
    // normals from them again (in its own numbering of the vertices): they must be
    // computeVertexNormals' of the smoothed vertices bit for bit (the same sums in the same fan
    // order), on a plane with a boundary and on a disk of 300 triangles around one vertex (a
    // previous corner that is no next corner of its fan; a valence past 255).
    TriangleMesh disk;
    const int rim = 300;
    disk.vertices.push_back({0, 0, 0.1f});
    for (int i = 0; i < rim; ++i) {
        const double a = 2 * 3.14159265358979323846 * i / rim;
        disk.vertices.push_back({float(std::cos(a)), float(std::sin(a)), float(0.05 * noise(std::uint64_t(i)))});
    }
    for (std::uint32_t i = 1; i <= std::uint32_t(rim); ++i) disk.triangles.push_back({0, i, i % rim + 1});
    for (const TriangleMesh& in : {noisyPlane(40, 0.2f), disk}) {
        TriangleMesh m = in;
        smoothMesh(m, MeshSmoothingSettings{});
        ASSERT_NE(m.vertices, in.vertices);
        TriangleMesh again = m;
        again.normals.clear();
        computeVertexNormals(again);
        EXPECT_EQ(again.normals, m.normals);
    }
}

TEST(MeshSmoothing, FeatureWeightsKeepCubeEdgesSharp) {
    const int n = 16;
    TriangleMesh feature = cube(n), uniform = cube(n);
    std::size_t mid = 0;  // the midpoint of the edge x = y = 0
    while (feature.vertices[mid] != Eigen::Vector3f(0, 0, float(n) / 2)) ++mid;
    const auto edgeInset = [mid](const TriangleMesh& m) {  // its distance from that edge
        return double(std::hypot(m.vertices[mid].x(), m.vertices[mid].y()));
    };
    smoothMesh(feature, MeshSmoothingSettings{});
    MeshSmoothingSettings off;
    off.featureAngle = 0;
    smoothMesh(uniform, off);
    const double withFeatures = edgeInset(feature), without = edgeInset(uniform);
    std::printf("[ smoothing ] cube %d: edge midpoint moved %.3f with feature weights, %.3f without\n", n,
                withFeatures, without);
    EXPECT_LT(withFeatures, 0.5 * without);
    // Face centres stay on their faces either way (a flat face is in the pass band).
    for (const TriangleMesh* m : {&feature, &uniform}) {
        for (const auto& v : m->vertices) {
            if (std::fabs(v.x() - n / 2.0f) < 0.01f && std::fabs(v.y() - n / 2.0f) < 0.01f) {
                EXPECT_TRUE(std::fabs(v.z()) < 0.01f || std::fabs(v.z() - float(n)) < 0.01f) << v.transpose();
            }
        }
    }
}

TEST(MeshSmoothing, TranslationInvariant) {
    const float R = 10;
    TriangleMesh here = noisySphere(4, R, 0.2f);
    TriangleMesh far = here;
    const Eigen::Vector3f shift(1000, -1000, 1000);
    for (auto& v : far.vertices) v += shift;
    // The shifted input itself is rounded to float at 1000 (ulp 6e-5): compare with that input.
    for (std::size_t i = 0; i < here.vertices.size(); ++i) here.vertices[i] = far.vertices[i] - shift;
    smoothMesh(here, MeshSmoothingSettings{});
    smoothMesh(far, MeshSmoothingSettings{});
    double worst = 0, worstNormal = 0;
    for (std::size_t i = 0; i < here.vertices.size(); ++i) {
        worst = std::max(worst, double((far.vertices[i] - shift - here.vertices[i]).norm()));
        worstNormal = std::max(worstNormal, double((far.normals[i] - here.normals[i]).norm()));
    }
    std::printf("[ smoothing ] shift by 1000: largest difference %.2g (vertices), %.2g (normals)\n", worst,
                worstNormal);
    EXPECT_LT(worst, 1.5e-4);  // about one float ulp at 1000 (6.1e-5)
    EXPECT_LT(worstNormal, 1e-3);
}

TEST(MeshSmoothing, ThreadCountInvariant) {
    const TriangleMesh in = noisySphere(5, 10, 0.2f);  // 10242 vertices: several tasks
    TriangleMesh one = in, two = in;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        smoothMesh(one, MeshSmoothingSettings{});
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        smoothMesh(two, MeshSmoothingSettings{});
    }
    ASSERT_EQ(one.vertices.size(), two.vertices.size());
    for (std::size_t i = 0; i < one.vertices.size(); ++i) {
        ASSERT_EQ(one.vertices[i], two.vertices[i]) << i;
        ASSERT_EQ(one.normals[i], two.normals[i]) << i;
    }
}

TEST(MeshSmoothing, ZeroIterationsAndEmptyMeshesChangeNothing) {
    TriangleMesh m = noisySphere(2, 1, 0.1f);
    m.normals.assign(m.vertices.size(), Eigen::Vector3f(1, 2, 3));  // not even unit: must stay
    m.velocities.assign(m.vertices.size(), Eigen::Vector3f(4, 5, 6));
    const TriangleMesh in = m;
    MeshSmoothingSettings off;
    off.iterations = 0;
    smoothMesh(m, off);
    EXPECT_EQ(m.vertices, in.vertices);
    EXPECT_EQ(m.normals, in.normals);

    smoothMesh(m, MeshSmoothingSettings{});  // velocities are not touched by the smoothing
    EXPECT_EQ(m.velocities, in.velocities);
    EXPECT_NE(m.vertices, in.vertices);

    TriangleMesh empty;
    EXPECT_NO_THROW(smoothMesh(empty, MeshSmoothingSettings{}));
    EXPECT_TRUE(empty.vertices.empty() && empty.normals.empty() && empty.triangles.empty());
    TriangleMesh points;  // vertices, no triangles
    points.vertices = {{1, 2, 3}, {4, 5, 6}};
    smoothMesh(points, MeshSmoothingSettings{});
    EXPECT_EQ(points.vertices[1], Eigen::Vector3f(4, 5, 6));

    StageTimer timer;
    smoothMesh(empty, MeshSmoothingSettings{}, timer);
    ASSERT_EQ(timer.stages().size(), 1u);
    EXPECT_EQ(timer.stages()[0].first, "smooth mesh");
}

TEST(MeshSmoothing, OneIterationAndFixedOnlyMeshesAreFine) {
    TriangleMesh m = noisySphere(3, 1, 0.05f);
    const Radial before = radial(m, 1);
    MeshSmoothingSettings one;
    one.iterations = 1;
    smoothMesh(m, one);
    EXPECT_LT(radial(m, 1).rms, before.rms);
    TriangleMesh triangle;  // every vertex on the boundary: nothing moves
    triangle.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    triangle.triangles = {{0, 1, 2}};
    smoothMesh(triangle, MeshSmoothingSettings{});
    EXPECT_EQ(triangle.vertices[1], Eigen::Vector3f(1, 0, 0));
    EXPECT_EQ(triangle.normals[0], Eigen::Vector3f(0, 0, 1));
}

TEST(MeshSmoothing, ExactlyTheVerticesOfAClosedOrientedFanMove) {
    // A noisy plane with defects of the valences 3 .. 8 the smoothing's unrolled kernels see: a
    // flipped triangle, a duplicated one, a degenerate one, a triangle joining far vertices (a
    // second fan), a hole of two triangles, a fan with a corner twice. A vertex is interior when every directed edge v -> a of its corners occurs
    // once and a -> v once, with no degenerate corner; exactly those move, all others stay bit
    // for bit (the boundary and every vertex of a defect).
    TriangleMesh m = noisyPlane(14, 0.3f);
    const auto id = [](int i, int j) { return std::uint32_t(i * 15 + j); };
    std::swap(m.triangles[2 * (3 * 14 + 3)][1], m.triangles[2 * (3 * 14 + 3)][2]);  // flipped
    m.triangles.push_back(m.triangles[2 * (3 * 14 + 10) + 1]);                     // duplicated
    m.triangles.push_back({id(10, 3), id(10, 4), id(10, 4)});                       // degenerate
    m.triangles.push_back({id(10, 10), id(7, 12), id(12, 7)});                      // a second fan
    const auto hole = m.triangles.begin() + 2 * (7 * 14 + 5);                       // a hole: valences 4, 5
    m.triangles.erase(hole, hole + 2);
    // Apart: v with the next corners a, a, c and the previous c, y, a (each next corner once
    // among the previous ones, but a twice among the next).
    const std::uint32_t v = std::uint32_t(m.vertices.size()), a = v + 1, c = v + 2, y = v + 3;
    for (int k = 0; k < 4; ++k) m.vertices.emplace_back(20.0f + float(k % 2), 20.0f + float(k / 2), 0.1f * float(k));
    m.triangles.insert(m.triangles.end(), {{v, a, c}, {v, a, y}, {v, c, a}});
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (const auto& t : m.triangles)
        for (int c = 0; c < 3; ++c) ++directed[{t[c], t[(c + 1) % 3]}];
    std::vector<char> interior(m.vertices.size(), 1), used(m.vertices.size(), 0);
    for (const auto& t : m.triangles)
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t v = t[c], a = t[(c + 1) % 3], b = t[(c + 2) % 3];
            used[v] = 1;
            if (a == v || b == v || a == b || directed[{v, a}] != 1 || directed[{a, v}] != 1) interior[v] = 0;
        }
    int moving = 0, valences[9] = {};
    const VertexRings rings = buildVertexRings(m);
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
        moving += used[v] && interior[v];
        valences[std::min<std::uint32_t>(8, rings.offsets[v + 1] - rings.offsets[v])] += !interior[v];
        EXPECT_EQ(rings.fixed[v], used[v] && interior[v] ? 0 : 1) << v;
    }
    EXPECT_EQ(moving, 13 * 13 - 3 - 3 - 2 - 3 - 4 + 1);  // + c: (v, a, c) and (v, c, a) close its fan
    for (int n = 3; n <= 8; ++n) EXPECT_GT(valences[n], 0) << "no fixed vertex of valence " << n;
    const TriangleMesh before = m;
    smoothMesh(m, MeshSmoothingSettings{});
    for (std::size_t v = 0; v < m.vertices.size(); ++v)
        EXPECT_EQ(m.vertices[v] != before.vertices[v], bool(used[v] && interior[v])) << v;
}

TEST(MeshSmoothing, SettingsOutsideTheirRangesThrow) {
    TriangleMesh m = noisySphere(1, 1, 0.1f);
    const auto bad = [&](auto set) {
        MeshSmoothingSettings s;
        set(s);
        EXPECT_THROW(smoothMesh(m, s), std::invalid_argument);
    };
    bad([](MeshSmoothingSettings& s) { s.iterations = -1; });
    bad([](MeshSmoothingSettings& s) { s.iterations = 1001; });
    bad([](MeshSmoothingSettings& s) { s.passBand = 0; });
    bad([](MeshSmoothingSettings& s) { s.passBand = 1; });
    bad([](MeshSmoothingSettings& s) { s.featureAngle = -1; });
    bad([](MeshSmoothingSettings& s) { s.featureAngle = std::nan(""); });
    bad([](MeshSmoothingSettings& s) { s.featureFloor = 1.5; });
    bad([](MeshSmoothingSettings& s) { s.featurePreSmoothing = -1; });
}
