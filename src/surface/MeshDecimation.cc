#include "surface/MeshDecimation.h"

#include <Eigen/Geometry>
#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace aniso {

namespace {

using Indices = std::vector<unsigned int>;

/// Keeps the entries of `values` whose `kept` flag is set, in order (nothing when it is empty:
/// a mesh without velocities).
template <typename T>
void compact(std::vector<T>& values, const std::vector<std::uint8_t>& kept) {
    if (values.size() != kept.size()) return;
    std::size_t next = 0;
    for (std::size_t v = 0; v < values.size(); ++v)
        if (kept[v]) values[next++] = values[v];
    values.resize(next);
    values.shrink_to_fit();
}

/// The vertices of every edge of `indices` (triangles) that is not shared by exactly two
/// triangles in opposite directions, and of triangles on the same three vertices: empty when the
/// mesh is closed, oriented and edge-manifold without flat folds.
std::vector<unsigned int> badEdgeVertices(const Indices& indices) {
    std::vector<std::uint64_t> directed;
    directed.reserve(indices.size());
    for (std::size_t t = 0; t < indices.size(); t += 3)
        for (int e = 0; e < 3; ++e)
            directed.push_back(std::uint64_t(indices[t + std::size_t(e)]) << 32 | indices[t + std::size_t(e + 1) % 3]);
    std::sort(directed.begin(), directed.end());
    std::vector<unsigned int> bad;
    // Two triangles on the same three vertices (a droplet or a neck collapsed flat): every edge
    // twice in opposite directions, but no volume.
    std::vector<std::array<unsigned int, 3>> sorted(indices.size() / 3);
    for (std::size_t t = 0; t < sorted.size(); ++t) {
        sorted[t] = {indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]};
        std::sort(sorted[t].begin(), sorted[t].end());
    }
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t t = 1; t < sorted.size(); ++t)
        if (sorted[t] == sorted[t - 1]) bad.insert(bad.end(), sorted[t].begin(), sorted[t].end());
    for (std::size_t k = 0; k < directed.size(); ++k) {
        const std::uint64_t key = directed[k], back = key << 32 | key >> 32;
        const bool repeated = (k > 0 && directed[k - 1] == key) || (k + 1 < directed.size() && directed[k + 1] == key);
        if (repeated || !std::binary_search(directed.begin(), directed.end(), back)) {
            bad.push_back(unsigned(key >> 32));
            bad.push_back(unsigned(key & 0xffffffffu));
        }
    }
    return bad;
}

/// Whether triangle t of `indices` faces against the normals of its vertices (their sum): a
/// sliver folded over.
bool facesInward(const Indices& indices, std::size_t t, const std::vector<Eigen::Vector3f>& vertices,
                 const std::vector<Eigen::Vector3f>& normals) {
    const unsigned a = indices[t], b = indices[t + 1], c = indices[t + 2];
    const Eigen::Vector3f face = (vertices[b] - vertices[a]).cross(vertices[c] - vertices[a]);
    const Eigen::Vector3f n = normals[a] + normals[b] + normals[c];
    return face.dot(n) <= 0;
}

/// The vertices of the triangles of `indices` that face inwards (facesInward) and have a vertex
/// not flagged in `asMeshed` (the input's own inward triangles, whose vertices stay locked).
void inwardTriangleVertices(const Indices& indices, const std::vector<Eigen::Vector3f>& vertices,
                            const std::vector<Eigen::Vector3f>& normals, const std::vector<std::uint8_t>& asMeshed,
                            std::vector<unsigned int>& out) {
    if (normals.size() != vertices.size()) return;
    for (std::size_t t = 0; t < indices.size(); t += 3)
        if (facesInward(indices, t, vertices, normals) &&
            !(asMeshed[indices[t]] && asMeshed[indices[t + 1]] && asMeshed[indices[t + 2]]))
            out.insert(out.end(), {indices[t], indices[t + 1], indices[t + 2]});
}

/// The connected component of each vertex of `indices` (triangles sharing a vertex), numbered
/// by the root of a union-find.
std::vector<unsigned int> components(const Indices& indices, std::size_t vertexCount) {
    std::vector<unsigned int> parent(vertexCount);
    for (std::size_t v = 0; v < vertexCount; ++v) parent[v] = unsigned(v);
    const auto find = [&](unsigned x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    };
    for (std::size_t k = 0; k < indices.size(); ++k) {
        const unsigned a = find(indices[k - k % 3]), b = find(indices[k]);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
    for (std::size_t v = 0; v < vertexCount; ++v) parent[v] = find(unsigned(v));
    return parent;
}

/// The vertices of every component of the input (`component`, of every vertex) that has no
/// triangle left in `kept`: a small droplet collapsed away.
void vanishedComponentVertices(const Indices& indices, const Indices& kept, const std::vector<unsigned int>& component,
                               std::vector<unsigned int>& out) {
    std::vector<std::uint8_t> present(component.size(), 0);
    for (unsigned v : kept) present[component[v]] = 1;
    for (unsigned v : indices)
        if (!present[component[v]]) out.push_back(v);
}

/// Flags `seeds` and every vertex within `rings` edges of them in the mesh `indices`.
void flagRings(const Indices& indices, std::size_t vertexCount, const std::vector<unsigned int>& seeds, int rings,
               std::vector<std::uint8_t>& flagged) {
    std::vector<unsigned int> start(vertexCount + 1, 0), neighbours(2 * indices.size());
    for (std::size_t t = 0; t < indices.size(); t += 3)
        for (int e = 0; e < 3; ++e) start[indices[t + std::size_t(e)] + 1] += 2;
    for (std::size_t v = 0; v < vertexCount; ++v) start[v + 1] += start[v];
    std::vector<unsigned int> fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < indices.size(); t += 3)
        for (int e = 0; e < 3; ++e) {
            const unsigned a = indices[t + std::size_t(e)];
            neighbours[fill[a]++] = indices[t + std::size_t(e + 1) % 3];
            neighbours[fill[a]++] = indices[t + std::size_t(e + 2) % 3];
        }
    std::vector<unsigned int> front(seeds);  // flagged already or not: the rings grow from each
    for (unsigned v : seeds) flagged[v] = 1;
    for (int r = 0; r < rings; ++r) {
        std::vector<unsigned int> next;
        for (unsigned v : front)
            for (unsigned k = start[v]; k < start[v + 1]; ++k)
                if (!flagged[neighbours[k]]) flagged[neighbours[k]] = 1, next.push_back(neighbours[k]);
        front.swap(next);
    }
}

/// meshopt_simplify of `indices` with the vertices flagged in `locked` kept in place: each gets
/// a degenerate triangle (v, v, v), which meshopt classifies as locked (more than one open edge)
/// and drops from its result (its indices are equal).
Indices simplify(const Indices& indices, const std::vector<Eigen::Vector3f>& vertices, float relativeError,
                 const std::vector<std::uint8_t>& locked) {
    Indices input = indices;
    for (std::size_t v = 0; v < locked.size(); ++v)
        if (locked[v]) input.insert(input.end(), {unsigned(v), unsigned(v), unsigned(v)});
    Indices out(input.size());
    out.resize(meshopt_simplify(out.data(), input.data(), input.size(), vertices.front().data(), vertices.size(),
                                sizeof(Eigen::Vector3f), 0, relativeError, 0, nullptr));
    return out;
}

}  // namespace

MeshDecimationReport decimateMesh(TriangleMesh& mesh, const MeshDecimationSettings& settings) {
    MeshDecimationReport report;
    report.trianglesBefore = report.trianglesAfter = mesh.triangles.size();
    report.verticesBefore = report.verticesAfter = mesh.vertices.size();
    if (!(settings.maxError > 0) || mesh.triangles.empty()) return report;
    static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "vertices: packed float triples");
    static_assert(sizeof(std::array<std::uint32_t, 3>) == 3 * sizeof(std::uint32_t), "triangles: packed triples");
    const Indices indices(mesh.triangles.front().data(), mesh.triangles.front().data() + 3 * mesh.triangles.size());
    // A mesh that is not closed and edge-manifold already is left alone (the check below could
    // not tell the decimation's faults from its own).
    if (!badEdgeVertices(indices).empty()) return report;
    // meshopt_simplify's error is relative to the mesh's extent (meshopt_simplifyScale, world units).
    const float scale = meshopt_simplifyScale(mesh.vertices.front().data(), mesh.vertices.size(), sizeof(Eigen::Vector3f));
    if (!(scale > 0)) return report;
    const float relativeError = float(settings.maxError / double(scale));

    // meshopt_simplify has no link condition: a collapse can pinch two sheets into an edge of
    // four triangles (a thin neck, a pair of triangles folded onto each other); and its flip
    // test (90 degrees against the triangle before the collapse) lets a sliver face inwards.
    // Where that happens, the vertices within a few rings of the faulty edges and triangles are
    // locked and the whole mesh is simplified again, with wider rings each time; after the last
    // try, the mesh as it was. The vertices of triangles that faced inwards as meshed stay.
    constexpr int kAttempts = 8;  // locks within 2, 4, ..., 128 rings before the last
    std::vector<std::uint8_t> asMeshed(mesh.vertices.size(), 0);
    if (mesh.normals.size() == mesh.vertices.size())
        for (std::size_t t = 0; t < indices.size(); t += 3)
            if (facesInward(indices, t, mesh.vertices, mesh.normals))
                asMeshed[indices[t]] = asMeshed[indices[t + 1]] = asMeshed[indices[t + 2]] = 1;
    std::vector<std::uint8_t> locked = asMeshed;
    const std::vector<unsigned int> component = components(indices, mesh.vertices.size());
    Indices kept;
    bool closed = false;
    for (int attempt = 0, rings = 2; attempt < kAttempts && !closed; ++attempt, rings *= 2) {
        kept = simplify(indices, mesh.vertices, relativeError, locked);
        std::vector<unsigned int> bad = badEdgeVertices(kept);
        inwardTriangleVertices(kept, mesh.vertices, mesh.normals, asMeshed, bad);
        vanishedComponentVertices(indices, kept, component, bad);
        closed = bad.empty();
        if (!closed) flagRings(indices, mesh.vertices.size(), bad, rings, locked);
        report.attempts = attempt + 1;
    }
    if (!closed) return report;

    // The surviving vertices, renumbered in their original order.
    std::vector<std::uint8_t> used(mesh.vertices.size(), 0);
    for (unsigned v : kept) used[v] = 1;
    std::vector<std::uint32_t> renumbered(mesh.vertices.size(), 0);
    std::uint32_t next = 0;
    for (std::size_t v = 0; v < used.size(); ++v)
        if (used[v]) renumbered[v] = next++;
    mesh.triangles.resize(kept.size() / 3);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) mesh.triangles[t][std::size_t(c)] = renumbered[kept[3 * t + std::size_t(c)]];
    mesh.triangles.shrink_to_fit();
    compact(mesh.vertices, used);
    compact(mesh.normals, used);
    compact(mesh.velocities, used);
    report.trianglesAfter = mesh.triangles.size();
    report.verticesAfter = mesh.vertices.size();
    return report;
}

MeshDecimationReport decimateMesh(TriangleMesh& mesh, const MeshDecimationSettings& settings, StageTimer& timer) {
    if (!(settings.maxError > 0) || mesh.triangles.empty()) return decimateMesh(mesh, settings);
    auto t = timer.scope("decimate");
    return decimateMesh(mesh, settings);
}

}  // namespace aniso
