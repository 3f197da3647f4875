// Measures of a triangle mesh against analytic references, for tests and benchmarks.
#pragma once

#include "surface/Mesh.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <utility>
#include <vector>

namespace aniso::shapes {

/// Every edge is shared by exactly two triangles, in opposite directions (closed, oriented manifold).
inline bool isClosedManifold(const TriangleMesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (const auto& t : m.triangles)
        for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
    for (const auto& [edge, count] : directed) {
        if (count != 1) return false;
        const auto back = directed.find({edge.second, edge.first});
        if (back == directed.end() || back->second != 1) return false;
    }
    return !m.triangles.empty();
}

/// V - E + F of a closed mesh (E = 3F/2), V the vertices used: 2 for one genus-0 surface whose
/// every vertex has one fan.
inline long eulerCharacteristic(const TriangleMesh& m) {
    std::vector<bool> used(m.vertices.size(), false);
    long v = 0;
    for (const auto& t : m.triangles)
        for (std::uint32_t i : t)
            if (!used[i]) used[i] = true, ++v;
    return v - long(3 * m.triangles.size() / 2) + long(m.triangles.size());
}

/// Connected components of triangles sharing a vertex.
inline int componentCount(const TriangleMesh& m) {
    std::vector<std::uint32_t> parent(m.vertices.size());
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    };
    for (const auto& t : m.triangles) {
        parent[find(t[1])] = find(t[0]);
        parent[find(t[2])] = find(t[0]);
    }
    std::vector<bool> used(m.vertices.size(), false);
    for (const auto& t : m.triangles)
        for (auto v : t) used[v] = true;
    int n = 0;
    for (std::uint32_t v = 0; v < m.vertices.size(); ++v)
        if (used[v] && find(v) == v) ++n;
    return n;
}

/// Enclosed volume by the divergence theorem, world units^3: positive when the triangles are
/// wound counter-clockwise seen from outside (outward normals).
inline double signedVolume(const TriangleMesh& m) {
    double v = 0;
    for (const auto& t : m.triangles)
        v += m.vertices[t[0]].cast<double>().dot(m.vertices[t[1]].cast<double>().cross(m.vertices[t[2]].cast<double>()));
    return v / 6.0;
}

/// Total area, world units^2.
inline double meshArea(const TriangleMesh& m) {
    double a = 0;
    for (const auto& t : m.triangles) {
        const Eigen::Vector3d p = m.vertices[t[0]].cast<double>(), q = m.vertices[t[1]].cast<double>(),
                              r = m.vertices[t[2]].cast<double>();
        a += 0.5 * (q - p).cross(r - p).norm();
    }
    return a;
}

struct DistanceStats {
    double mean = 0, rms = 0, max = 0;  ///< signed mean, rms and max |distance|
};

/// Statistics of signed distances d(v) over all vertices.
template <class Fn>
DistanceStats vertexDistances(const TriangleMesh& m, Fn&& signedDistance) {
    DistanceStats s;
    if (m.vertices.empty()) return s;
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
        const double d = signedDistance(m.worldVertex(i));
        s.mean += d;
        s.rms += d * d;
        s.max = std::max(s.max, std::fabs(d));
    }
    s.mean /= double(m.vertices.size());
    s.rms = std::sqrt(s.rms / double(m.vertices.size()));
    return s;
}

}  // namespace aniso::shapes
