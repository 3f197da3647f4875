// The edge-aware step after the smoothing (surface/EdgeSharpening): it sharpens a rounded edge,
// leaves faces far from edges and a smooth sphere bit for bit, and does not depend on the thread
// count.
#include "surface/EdgeSharpening.h"
#include "surface/MeshSmoothing.h"

#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>
#include <vector>

using namespace aniso;

namespace {

using Vec3d = Eigen::Vector3d;

/// The surface of the cube [-1, 1]^3 as n x n quads a face (two triangles each, vertices shared,
/// counter-clockwise seen from outside), every vertex mapped by `place`: closed and manifold.
TriangleMesh cubeMesh(int n, const std::function<Vec3d(const Vec3d&)>& place) {
    TriangleMesh mesh;
    std::map<std::array<int, 3>, std::uint32_t> index;
    const auto vertex = [&](std::array<int, 3> c) {
        auto [it, added] = index.emplace(c, std::uint32_t(mesh.vertices.size()));
        if (added) mesh.vertices.push_back(place(Vec3d(c[0], c[1], c[2]) * (2.0 / n) - Vec3d::Ones()).cast<float>());
        return it->second;
    };
    for (int a = 0; a < 3; ++a) {
        const int u = (a + 1) % 3, v = (a + 2) % 3;  // u x v = +a
        for (int side : {0, n})
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    std::array<std::uint32_t, 4> q;
                    const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
                    for (int k = 0; k < 4; ++k) {
                        std::array<int, 3> c{};
                        c[a] = side, c[u] = i + du[k], c[v] = j + dv[k];
                        q[k] = vertex(c);
                    }
                    if (side == n) {
                        mesh.triangles.push_back({q[0], q[1], q[2]});
                        mesh.triangles.push_back({q[0], q[2], q[3]});
                    } else {
                        mesh.triangles.push_back({q[0], q[2], q[1]});
                        mesh.triangles.push_back({q[0], q[3], q[2]});
                    }
                }
    }
    computeVertexNormals(mesh);
    return mesh;
}

constexpr double kHalf = 12;   // half extent of the box, mesh units (voxels)
constexpr double kRound = 1.5; // radius of its rounded edges: the smoothed .obj box edge of the accuracy benchmark (0.76 r)
constexpr int kCells = 24;     // quads along a face: edges of ~1 voxel

/// A box of half extent kHalf whose edges and corners are rounded with radius kRound.
TriangleMesh roundedBox() {
    return cubeMesh(kCells, [](const Vec3d& p) {
        const Vec3d x = p * kHalf, inner = x.cwiseMax(-(kHalf - kRound)).cwiseMin(kHalf - kRound);
        return Vec3d(inner + kRound * (x - inner).normalized());
    });
}

/// How far the mesh lies inside the sharp edge x = y = kHalf along its bisector (median over the
/// vertices near it, away from the corners), mesh units: kRound (sqrt 2 - 1) for the rounded box.
double edgeInset(const TriangleMesh& mesh) {
    std::vector<double> inset;
    for (const auto& v : mesh.vertices) {
        const double u = v.x() - kHalf, w = v.y() - kHalf;
        if (u > -2 * kRound && w > -2 * kRound && std::fabs(u - w) < 0.5 && std::fabs(v.z()) < kHalf / 2)
            inset.push_back(-(u + w) / std::sqrt(2.0));
    }
    EXPECT_GE(inset.size(), 5u);
    std::nth_element(inset.begin(), inset.begin() + inset.size() / 2, inset.end());
    return inset[inset.size() / 2];
}

EdgeSharpeningSettings on() {
    EdgeSharpeningSettings s;
    s.iterations = 4;
    return s;
}

}  // namespace

TEST(EdgeSharpening, SharpensARoundedEdgeAndLeavesFacesAlone) {
    const TriangleMesh before = roundedBox();
    TriangleMesh after = before;
    sharpenEdges(after, on());
    const double was = edgeInset(before), now = edgeInset(after);
    std::printf("[ rounded box ] edge inset %.3f -> %.3f (sharp edge: 0; rounded: %.3f)\n", was, now,
                kRound * (std::sqrt(2.0) - 1));
    EXPECT_NEAR(was, kRound * (std::sqrt(2.0) - 1), 0.05);
    EXPECT_LT(now, 0.6 * was);
    EXPECT_GT(now, -0.1);  // towards the edge, not beyond it
    // Face vertices farther than the feature zone (featureRings + 1 rings of ~1 voxel from where the
    // rounding starts) do not move at all.
    const double far = kHalf - kRound - (on().featureRings + 2);
    std::size_t faceVertices = 0, moved = 0;
    for (std::size_t i = 0; i < before.vertices.size(); ++i) {
        const Eigen::Vector3f a = before.vertices[i].cwiseAbs();
        const float second = std::max({std::min(a.x(), a.y()), std::min(a.y(), a.z()), std::min(a.x(), a.z())});
        if (second > far) continue;  // near an edge
        ++faceVertices;
        moved += before.vertices[i] != after.vertices[i];
    }
    EXPECT_GT(faceVertices, 300u);
    EXPECT_EQ(moved, 0u);
}

TEST(EdgeSharpening, SmoothSphereStaysBitForBit) {
    TriangleMesh sphere = cubeMesh(kCells, [](const Vec3d& p) { return Vec3d(20.0 * p.normalized()); });
    const TriangleMesh before = sphere;
    sharpenEdges(sphere, on());
    EXPECT_EQ(sphere.vertices, before.vertices);
}

TEST(EdgeSharpening, OffLeavesTheMeshBitForBit) {
    TriangleMesh box = roundedBox();
    const TriangleMesh before = box;
    sharpenEdges(box, EdgeSharpeningSettings{});
    EXPECT_EQ(box.vertices, before.vertices);
    EXPECT_EQ(box.normals, before.normals);
}

TEST(EdgeSharpening, SameMeshForAnyThreadCount) {
    std::vector<TriangleMesh> out;
    for (int threads : {1, 2}) {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
        TriangleMesh box = roundedBox();
        sharpenEdges(box, on());
        out.push_back(box);
    }
    EXPECT_EQ(out[0].vertices, out[1].vertices);
    EXPECT_EQ(out[0].normals, out[1].normals);
}

TEST(EdgeSharpening, SettingsOutsideTheirRangesThrow) {
    TriangleMesh box = roundedBox();
    for (auto change : std::vector<std::function<void(EdgeSharpeningSettings&)>>{
             [](EdgeSharpeningSettings& s) { s.iterations = -1; },
             [](EdgeSharpeningSettings& s) { s.featureRings = 101; },
             [](EdgeSharpeningSettings& s) { s.rankThreshold = 0; },
             [](EdgeSharpeningSettings& s) { s.maxStep = 2; }}) {
        EdgeSharpeningSettings s = on();
        change(s);
        EXPECT_THROW(sharpenEdges(box, s), std::invalid_argument);
    }
}

// A small droplet (here a rounded box of 602 vertices, below the step's 2000) is left as it is:
// every vertex of a small blob looks like a corner, and the step inflated one particle's droplet
// by 42 % (2 steps) before the guard.
TEST(EdgeSharpening, SmallPartsStayAsTheyAre) {
    TriangleMesh small = cubeMesh(10, [](const Vec3d& p) {
        const Vec3d x = p * 4.0, inner = x.cwiseMax(-2.5).cwiseMin(2.5);
        return Vec3d(inner + 1.5 * (x - inner).normalized());
    });
    ASSERT_LT(small.vertices.size(), 2000u);
    const TriangleMesh before = small;
    sharpenEdges(small, on());
    EXPECT_EQ(small.vertices, before.vertices);
}
