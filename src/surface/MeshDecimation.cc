#include "surface/MeshDecimation.h"

#include "surface/EdgeCollapse.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace aniso {

namespace {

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

}  // namespace

MeshDecimationReport decimateMesh(TriangleMesh& mesh, const MeshDecimationSettings& settings) {
    MeshDecimationReport report;
    report.trianglesBefore = report.trianglesAfter = mesh.triangles.size();
    report.verticesBefore = report.verticesAfter = mesh.vertices.size();
    if (!(settings.maxError > 0) || mesh.triangles.empty()) return report;
    // Where the mesh is not a closed oriented manifold (a vertex whose triangles are not one
    // fan), nothing moves nor is collapsed onto near it (collapseEdges).
    EdgeCollapseSettings collapse;
    collapse.maxError = settings.maxError;
    EdgeCollapseReport collapsed;
    const std::vector<Triangle> kept = collapseEdges(mesh.vertices, mesh.normals, mesh.triangles, collapse, &collapsed);
    report.collapses = collapsed.collapses;
    report.lockedVertices = collapsed.lockedVertices;

    // The surviving vertices, renumbered in their original order.
    std::vector<std::uint8_t> used(mesh.vertices.size(), 0);
    for (const Triangle& t : kept) used[t[0]] = used[t[1]] = used[t[2]] = 1;
    std::vector<std::uint32_t> renumbered(mesh.vertices.size(), 0);
    std::uint32_t next = 0;
    for (std::size_t v = 0; v < used.size(); ++v)
        if (used[v]) renumbered[v] = next++;
    mesh.triangles.resize(kept.size());
    for (std::size_t t = 0; t < kept.size(); ++t)
        for (std::size_t c = 0; c < 3; ++c) mesh.triangles[t][c] = renumbered[kept[t][c]];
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
