#include "surface/EdgeSharpening.h"

#include "surface/MeshSmoothing.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace aniso {

namespace {

using Vec3d = Eigen::Vector3d;
constexpr std::size_t kGrain = 4096;

template <typename Body>
void forEach(std::size_t count, const Body& body) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
    });
}

/// The tangent planes of vertex v and of its one-ring (positions p_j, unit vertex normals n_j)
/// as the quadric sum_j (n_j . (x + d - p_j))^2 in the move d of v (at x): A d = b at its
/// minimum, A = sum_j n_j n_j^T, b = sum_j n_j (n_j . (p_j - x)); A's eigen-decomposition.
struct RingQuadric {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Vec3d b = Vec3d::Zero();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;  ///< eigenvalues ascending

    RingQuadric(std::size_t v, const VertexRings& rings, const TriangleMesh& mesh) {
        const Vec3d x = mesh.vertices[v].cast<double>();
        const auto add = [&](std::uint32_t j) {
            const Vec3d n = mesh.normals[j].cast<double>();
            A.noalias() += n * n.transpose();
            b += n * n.dot(mesh.vertices[j].cast<double>() - x);
        };
        add(static_cast<std::uint32_t>(v));
        for (std::uint32_t k = rings.offsets[v]; k != rings.offsets[v + 1]; ++k) add(rings.neighbours[k]);
        eigen.computeDirect(A);
    }

    /// The normals disagree across two directions or more: an edge or a corner.
    bool isFeature(double rankThreshold) const {
        const Vec3d& l = eigen.eigenvalues();
        return l[2] > 0 && l[1] >= rankThreshold * l[2];
    }

    /// The minimum along the eigen-directions whose eigenvalue is >= rankThreshold x the largest,
    /// clamped to maxStep.
    Vec3d step(const EdgeSharpeningSettings& s) const {
        const Vec3d& l = eigen.eigenvalues();
        Vec3d d = Vec3d::Zero();
        if (!(l[2] > 0)) return d;
        for (int k = 0; k < 3; ++k) {
            if (l[k] < s.rankThreshold * l[2]) continue;
            const Vec3d e = eigen.eigenvectors().col(k);
            d += (e.dot(b) / l[k]) * e;
        }
        const double len = d.norm();
        return len > s.maxStep ? Vec3d(d * (s.maxStep / len)) : d;
    }
};

/// Connected parts of fewer vertices than this (a droplet of radius below ~9 voxels, 4.5 r at
/// the default voxel; one particle's droplet has ~130) are left alone: every vertex of a small
/// droplet looks like a corner, and the step would inflate it (one particle's droplet: volume
/// x1.42 at 2 steps, x2.05 at 4, before this guard).
constexpr std::uint32_t kMinPartVertices = 2000;

/// 1 at every vertex of a connected part (through triangles) of >= kMinPartVertices vertices.
std::vector<std::uint8_t> inLargeParts(const TriangleMesh& mesh) {
    std::vector<std::uint32_t> root(mesh.vertices.size());
    for (std::uint32_t v = 0; v < root.size(); ++v) root[v] = v;
    const auto find = [&](std::uint32_t v) {
        while (root[v] != v) v = root[v] = root[root[v]];
        return v;
    };
    for (const auto& t : mesh.triangles)
        for (int k = 1; k < 3; ++k) {
            const std::uint32_t a = find(t[0]), b = find(t[k]);
            if (a != b) root[std::max(a, b)] = std::min(a, b);
        }
    std::vector<std::uint32_t> size(root.size(), 0);
    for (std::uint32_t v = 0; v < root.size(); ++v) ++size[find(v)];
    std::vector<std::uint8_t> large(root.size());
    for (std::uint32_t v = 0; v < root.size(); ++v) large[v] = size[find(v)] >= kMinPartVertices ? 1 : 0;
    return large;
}

/// 1 at the vertices within featureRings rings of a feature vertex (as of the current normals)
/// of a large part.
std::vector<std::uint8_t> featureZone(const TriangleMesh& mesh, const VertexRings& rings, const EdgeSharpeningSettings& s) {
    const std::size_t nv = mesh.vertices.size();
    std::vector<std::uint8_t> zone(nv), grown(nv);
    forEach(nv, [&](std::size_t v) { zone[v] = RingQuadric(v, rings, mesh).isFeature(s.rankThreshold) ? 1 : 0; });
    for (int g = 0; g < s.featureRings; ++g) {
        forEach(nv, [&](std::size_t v) {
            std::uint8_t f = zone[v];
            for (std::uint32_t k = rings.offsets[v]; k != rings.offsets[v + 1]; ++k) f |= zone[rings.neighbours[k]];
            grown[v] = f;
        });
        zone.swap(grown);
    }
    const std::vector<std::uint8_t> large = inLargeParts(mesh);
    for (std::size_t v = 0; v < nv; ++v) zone[v] &= large[v];
    return zone;
}

void validate(const EdgeSharpeningSettings& s) {
    if (s.iterations < 0 || s.iterations > 1000)
        throw std::invalid_argument("edge sharpening: iterations must be in [0, 1000]");
    if (s.featureRings < 0 || s.featureRings > 100)
        throw std::invalid_argument("edge sharpening: feature rings must be in [0, 100]");
    if (!(s.rankThreshold > 0 && s.rankThreshold <= 1))
        throw std::invalid_argument("edge sharpening: rank threshold must be in (0, 1]");
    if (!(s.maxStep > 0 && s.maxStep <= 1)) throw std::invalid_argument("edge sharpening: max step must be in (0, 1]");
}

}  // namespace

void sharpenEdges(TriangleMesh& mesh, const EdgeSharpeningSettings& settings) {
    validate(settings);
    if (settings.iterations == 0 || mesh.triangles.empty()) return;
    const VertexRings rings = buildVertexRings(mesh);
    if (mesh.normals.size() != mesh.vertices.size()) computeVertexNormals(mesh);
    const std::vector<std::uint8_t> zone = featureZone(mesh, rings, settings);
    std::vector<Eigen::Vector3f> next = mesh.vertices;
    for (int it = 0; it < settings.iterations; ++it) {
        if (it > 0) computeVertexNormals(mesh);
        forEach(mesh.vertices.size(), [&](std::size_t v) {
            if (rings.fixed[v] || !zone[v]) return;
            next[v] = (mesh.vertices[v].cast<double>() + RingQuadric(v, rings, mesh).step(settings)).cast<float>();
        });
        mesh.vertices.swap(next);
    }
    computeVertexNormals(mesh);
}

void sharpenEdges(TriangleMesh& mesh, const EdgeSharpeningSettings& settings, StageTimer& timer) {
    if (settings.iterations == 0) return validate(settings);
    auto t = timer.scope("sharpen edges");
    sharpenEdges(mesh, settings);
}

}  // namespace aniso
