// The half-edge collapses of surface/EdgeCollapse.h on analytic closed meshes (sphere, box, torus,
// two droplets nearly touching, single-particle droplets of few triangles): the result stays
// closed, oriented and a 2-manifold of the same genus, keeps every component with >= 4 vertices,
// stays within its bound of the sphere, and is the same for 1 and 2 threads and any cell count.
#include "support/MeshMetrics.h"
#include "surface/EdgeCollapse.h"
#include "surface/MeshDecimation.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

using namespace aniso;

namespace {

using Vec3f = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
constexpr double kPi = 3.14159265358979323846;

/// Area-weighted vertex normals of `m` (outward for counter-clockwise triangles).
void setNormals(TriangleMesh& m) {
    m.normals.assign(m.vertices.size(), Vec3f::Zero());
    for (const auto& t : m.triangles) {
        const Vec3f n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
        for (auto v : t) m.normals[v] += n;
    }
    for (auto& n : m.normals) n.normalize();
}

/// Appends `b` to `a` (its vertices renumbered after a's).
void append(TriangleMesh& a, const TriangleMesh& b) {
    const auto offset = std::uint32_t(a.vertices.size());
    a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
    a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
    for (auto t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

/// An icosahedron subdivided `levels` times, on the sphere of radius r about c.
TriangleMesh icosphere(int levels, double r, const Vec3d& c = Vec3d::Zero()) {
    const double g = (1 + std::sqrt(5.0)) / 2;
    std::vector<Vec3d> p = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                            {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    std::vector<Triangle> t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                               {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                               {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        const auto middle = [&](std::uint32_t a, std::uint32_t b) {
            const auto key = std::minmax(a, b);
            const auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            p.push_back((p[a] + p[b]) / 2);
            return mid[key] = std::uint32_t(p.size() - 1);
        };
        std::vector<Triangle> next;
        for (const auto& f : t) {
            const std::uint32_t a = middle(f[0], f[1]), b = middle(f[1], f[2]), d = middle(f[2], f[0]);
            next.insert(next.end(), {Triangle{f[0], a, d}, Triangle{f[1], b, a}, Triangle{f[2], d, b}, Triangle{a, b, d}});
        }
        t.swap(next);
    }
    TriangleMesh m;
    for (const auto& q : p) m.vertices.push_back((c + r * q.normalized()).cast<float>());
    m.triangles = t;
    setNormals(m);
    return m;
}

/// A torus (radii R, r about the z axis), n x k quads split into triangles.
TriangleMesh torus(double R, double r, std::uint32_t n, std::uint32_t k) {
    TriangleMesh m;
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = 0; j < k; ++j) {
            const double u = 2 * kPi * i / n, v = 2 * kPi * j / k;
            m.vertices.push_back(Vec3d((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)).cast<float>());
        }
    const auto id = [&](std::uint32_t i, std::uint32_t j) { return (i % n) * k + j % k; };
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = 0; j < k; ++j) {
            m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    setNormals(m);
    return m;
}

/// The surface of the box [-a, a]^3, each face an n x n grid of squares split into triangles.
TriangleMesh box(double a, int n) {
    TriangleMesh m;
    std::map<std::array<int, 3>, std::uint32_t> index;
    const auto vertex = [&](std::array<int, 3> g) {
        const auto it = index.find(g);
        if (it != index.end()) return it->second;
        m.vertices.push_back((Vec3d(g[0], g[1], g[2]) * (2 * a / n) - Vec3d::Constant(a)).cast<float>());
        return index[g] = std::uint32_t(m.vertices.size() - 1);
    };
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    std::array<std::uint32_t, 4> q;
                    const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
                    for (int c = 0; c < 4; ++c) {
                        std::array<int, 3> g;
                        g[axis] = side * n, g[u] = i + di[c], g[v] = j + dj[c];
                        q[c] = vertex(g);
                    }
                    if (side == 1) m.triangles.insert(m.triangles.end(), {Triangle{q[0], q[1], q[2]}, Triangle{q[0], q[2], q[3]}});
                    else m.triangles.insert(m.triangles.end(), {Triangle{q[0], q[2], q[1]}, Triangle{q[0], q[3], q[2]}});
                }
        }
    setNormals(m);
    return m;
}

/// Every vertex's triangles form one fan (no pinched vertex).
bool everyVertexOneFan(const TriangleMesh& m) {
    std::vector<std::map<std::uint32_t, std::uint32_t>> fan(m.vertices.size());  // after -> before
    for (const auto& t : m.triangles)
        for (int c = 0; c < 3; ++c)
            if (!fan[t[c]].emplace(t[(c + 1) % 3], t[(c + 2) % 3]).second) return false;
    for (const auto& f : fan) {
        if (f.empty()) continue;
        std::size_t steps = 0;
        std::uint32_t x = f.begin()->first;
        do {
            const auto it = f.find(x);
            if (it == f.end()) return false;
            x = it->second;
        } while (++steps <= f.size() && x != f.begin()->first);
        if (steps != f.size()) return false;
    }
    return true;
}

/// The number of vertices used by each component (triangles sharing a vertex), smallest first.
std::vector<std::size_t> componentSizes(const TriangleMesh& m) {
    std::vector<std::uint32_t> parent(m.vertices.size());
    for (std::uint32_t v = 0; v < parent.size(); ++v) parent[v] = v;
    const auto find = [&](std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    };
    std::vector<bool> used(m.vertices.size(), false);
    for (const auto& t : m.triangles)
        for (auto v : t) parent[find(v)] = find(t[0]), used[v] = true;
    std::map<std::uint32_t, std::size_t> size;
    for (std::uint32_t v = 0; v < parent.size(); ++v)
        if (used[v]) ++size[find(v)];
    std::vector<std::size_t> out;
    for (const auto& [root, s] : size) out.push_back(s);
    std::sort(out.begin(), out.end());
    return out;
}

/// No triangle faces against the sum of its vertices' normals.
bool facesAlongNormals(const TriangleMesh& m) {
    for (const auto& t : m.triangles) {
        const Vec3f n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
        if (!(n.dot(m.normals[t[0]] + m.normals[t[1]] + m.normals[t[2]]) > 0)) return false;
    }
    return true;
}

/// Decimates `in` at `bound` (world units) and checks what every result must be: closed,
/// oriented, a 2-manifold of the same Euler characteristic and components, none under 4
/// vertices, triangles facing along their normals, survivors a subset of the input. Returns it.
TriangleMesh decimateChecked(const TriangleMesh& in, double bound, const std::string& what) {
    TriangleMesh m = in;
    MeshDecimationSettings s;
    s.maxError = bound;
    const MeshDecimationReport r = decimateMesh(m, s);
    EXPECT_EQ(r.trianglesAfter, m.triangles.size()) << what;
    EXPECT_TRUE(shapes::isClosedManifold(m)) << what;
    EXPECT_TRUE(everyVertexOneFan(m)) << what;
    EXPECT_EQ(shapes::eulerCharacteristic(m), shapes::eulerCharacteristic(in)) << what;
    const std::vector<std::size_t> before = componentSizes(in), after = componentSizes(m);
    EXPECT_EQ(after.size(), before.size()) << what;
    if (!after.empty()) {
        EXPECT_GE(after.front(), 4u) << what;
    }
    EXPECT_GT(shapes::signedVolume(m), 0) << what;
    EXPECT_TRUE(facesAlongNormals(m)) << what;
    std::map<std::array<float, 3>, Vec3f> inputNormal;
    for (std::size_t v = 0; v < in.vertices.size(); ++v)
        inputNormal[{in.vertices[v].x(), in.vertices[v].y(), in.vertices[v].z()}] = in.normals[v];
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
        const auto it = inputNormal.find({m.vertices[v].x(), m.vertices[v].y(), m.vertices[v].z()});
        EXPECT_TRUE(it != inputNormal.end()) << what << ": vertex " << v << " is not an input vertex";
        if (it != inputNormal.end()) {
            EXPECT_EQ(it->second, m.normals[v]) << what;
        }
    }
    return m;
}

}  // namespace

// The sphere (radius 1, 20,480 triangles, edge ~0.03): closed and oriented at every bound, fewer
// triangles as the bound grows, every triangle's centroid within 3 x the bound of the sphere
// beyond the input's own chord error (the bound is a root mean square over planes, not a maximum).
TEST(EdgeCollapse, SphereStaysClosedAndWithinItsBound) {
    const TriangleMesh in = icosphere(5, 1.0);
    double inputSag = 0;
    for (const auto& t : in.triangles)
        inputSag = std::max(inputSag, 1 - ((in.vertices[t[0]] + in.vertices[t[1]] + in.vertices[t[2]]) / 3).cast<double>().norm());
    std::size_t previous = in.triangles.size();
    for (double bound : {1e-3, 3e-3, 1e-2, 3e-2}) {
        const std::string what = "sphere " + std::to_string(bound);
        const TriangleMesh m = decimateChecked(in, bound, what);
        EXPECT_LT(m.triangles.size(), previous) << what;
        previous = m.triangles.size();
        double sag = 0;
        for (const auto& t : m.triangles)
            sag = std::max(sag, std::abs(1 - ((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3).cast<double>().norm()));
        EXPECT_LE(sag, inputSag + 3 * bound) << what;
        EXPECT_NEAR(shapes::signedVolume(m) / shapes::signedVolume(in), 1.0, 3 * bound * 4 * kPi / (4 * kPi / 3)) << what;
    }
    EXPECT_LT(previous, in.triangles.size() / 10);
}

// The box: flat faces collapse to few triangles; its corners and edges stay (a collapse along a
// face into an edge would turn triangles by 90 degrees).
TEST(EdgeCollapse, BoxKeepsItsCornersAndShrinksItsFaces) {
    const TriangleMesh in = box(1.0, 24);
    const TriangleMesh m = decimateChecked(in, 1e-3, "box");
    EXPECT_LT(m.triangles.size(), in.triangles.size() / 10);
    int corners = 0;
    for (const Vec3f& p : m.vertices) corners += (p.cwiseAbs() - Vec3f::Ones()).norm() < 1e-6f;
    EXPECT_EQ(corners, 8);
    EXPECT_NEAR(shapes::signedVolume(m), 8.0, 1e-4);
}

// The torus keeps genus 1 (Euler characteristic 0).
TEST(EdgeCollapse, TorusKeepsItsGenus) {
    const TriangleMesh in = torus(1.0, 0.3, 120, 40);
    ASSERT_EQ(shapes::eulerCharacteristic(in), 0);
    std::size_t previous = in.triangles.size();
    for (double bound : {1e-3, 1e-2, 0.1}) {
        const TriangleMesh m = decimateChecked(in, bound, "torus " + std::to_string(bound));
        EXPECT_LT(m.triangles.size(), previous);
        previous = m.triangles.size();
    }
    EXPECT_LT(previous, in.triangles.size() / 4);
}

// Two droplets 1e-4 apart (their vertices in the same cells) and single-particle droplets of 20
// and 80 triangles: at any bound, even far beyond their size, each keeps >= 4 vertices, closed.
TEST(EdgeCollapse, DropletsNeverVanish) {
    TriangleMesh pair = icosphere(3, 0.1);
    append(pair, icosphere(3, 0.1, Vec3d(0.2001, 0, 0)));
    TriangleMesh small = icosphere(0, 0.01, Vec3d(1, 0, 0));
    append(small, icosphere(1, 0.01, Vec3d(1.1, 0, 0)));
    for (double bound : {1e-3, 1e-2, 1.0}) {
        const TriangleMesh p = decimateChecked(pair, bound, "pair " + std::to_string(bound));
        const TriangleMesh s = decimateChecked(small, bound, "small " + std::to_string(bound));
        if (bound >= 1e-2) {
            EXPECT_LT(s.triangles.size(), small.triangles.size());
        }
    }
    TriangleMesh tetrahedron;
    tetrahedron.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    tetrahedron.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    setNormals(tetrahedron);
    const TriangleMesh t = decimateChecked(tetrahedron, 10.0, "tetrahedron");
    EXPECT_EQ(t.triangles.size(), 4u);
}

// The same triangles with 1 and 2 threads, with the default cells and with cells of 3 mean edges
// (many cells, most vertices near a cell face, so the three passes matter).
TEST(EdgeCollapse, SameForAnyThreadCount) {
    TriangleMesh in = icosphere(5, 1.0);
    append(in, torus(1.0, 0.3, 120, 40));
    for (double cell : {0.0, 0.1}) {
        EdgeCollapseSettings s;
        s.maxError = 3e-3;
        s.cellSize = cell;
        std::vector<Triangle> one, two;
        EdgeCollapseReport r1, r2;
        {
            tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
            one = collapseEdges(in.vertices, in.normals, in.triangles, s, &r1);
        }
        {
            tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
            two = collapseEdges(in.vertices, in.normals, in.triangles, s, &r2);
        }
        EXPECT_LT(one.size(), in.triangles.size() * 9 / 10) << cell;
        EXPECT_EQ(one, two) << cell;
        EXPECT_EQ(r1.collapses, r2.collapses) << cell;
    }
}

// A droplet far away (a tetrahedron, never collapsed) stretches the cell grid beyond a dense
// array (the cells are then found by sorting their keys): the sphere's collapses stay the same,
// as the grid's origin and cell size are.
TEST(EdgeCollapse, AFarDropletChangesNothingElse) {
    const TriangleMesh sphere = icosphere(5, 1.0);
    TriangleMesh tetra;
    tetra.vertices = {Vec3f(1e4f, 0, 0), Vec3f(1e4f + 0.1f, 0, 0), Vec3f(1e4f, 0.1f, 0), Vec3f(1e4f, 0, 0.1f)};
    tetra.triangles = {Triangle{0, 2, 1}, Triangle{0, 1, 3}, Triangle{0, 3, 2}, Triangle{1, 2, 3}};
    setNormals(tetra);
    TriangleMesh both = sphere;
    append(both, tetra);
    EdgeCollapseSettings s;
    s.maxError = 3e-3;
    s.cellSize = 0.1;  // 1e5 x 20 x 20 cells with the droplet
    const std::vector<Triangle> alone = collapseEdges(sphere.vertices, sphere.normals, sphere.triangles, s);
    const std::vector<Triangle> withDroplet = collapseEdges(both.vertices, both.normals, both.triangles, s);
    ASSERT_LT(alone.size(), sphere.triangles.size() * 9 / 10);
    ASSERT_EQ(withDroplet.size(), alone.size() + 4);
    EXPECT_TRUE(std::equal(alone.begin(), alone.end(), withDroplet.begin()));
    const auto offset = std::uint32_t(sphere.vertices.size());
    for (std::size_t k = 0; k < 4; ++k)
        for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(withDroplet[alone.size() + k][c], tetra.triangles[k][c] + offset);
}
