// Decimation of the finished (smoothed) mesh: fewer triangles where the shape allows, by edge
// collapses onto surviving vertices under a quadric error bound (meshoptimizer's
// meshopt_simplify: Garland & Heckbert quadrics, topology-preserving, no triangle flips).
// Runs after the smoothing and after the level set, so a .vdb is unchanged. Every surviving
// vertex keeps its position, normal and velocity bit for bit; the vertex arrays are compacted
// in their original order (the survivors are a subsequence of the input's vertices) and the
// triangles are those meshopt_simplify returns, in its order.
// Deterministic and independent of the thread count (one serial call). No OpenVDB here.
#pragma once

#include "core/StageTimer.h"
#include "surface/Mesh.h"

#include <cstddef>

namespace aniso {

struct MeshDecimationSettings {
    /// Largest error a collapse may introduce, world units: the square root of the collapse's
    /// quadric error (the area-weighted mean squared distance of the moved vertex to the planes
    /// of its original triangles). 0: off (the mesh stays bit for bit as it is). resolveSettings
    /// sets it from SurfaceSettings::decimationErrorVoxels (voxels) x the voxel size.
    double maxError = 0;
};

struct MeshDecimationReport {
    std::size_t trianglesBefore = 0, trianglesAfter = 0;
    std::size_t verticesBefore = 0, verticesAfter = 0;
    /// Calls of meshopt_simplify (1 unless a collapse broke the manifold and vertices were locked).
    int attempts = 0;
};

/// Decimates `mesh` in place (vertices, normals, velocities and triangles); nothing when
/// settings.maxError <= 0, the mesh has no triangles or is not closed and edge-manifold. The
/// result is closed, oriented and edge-manifold, has no two triangles on the same vertices, keeps
/// every component (droplet), and no triangle faces against its vertices' normals that did not
/// as meshed: where a collapse would break that (meshopt has no link
/// condition, and a weaker flip test), the vertices near it are locked and the mesh simplified
/// again (up to 8 calls), else the mesh stays as it was. Stage "decimate" on `timer`.
MeshDecimationReport decimateMesh(TriangleMesh& mesh, const MeshDecimationSettings& settings, StageTimer& timer);

/// The same without a timer.
MeshDecimationReport decimateMesh(TriangleMesh& mesh, const MeshDecimationSettings& settings);

}  // namespace aniso
