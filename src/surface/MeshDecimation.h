// Decimation of the finished (smoothed) mesh: fewer triangles where the shape allows, by
// half-edge collapses onto surviving vertices under a quadric error bound (surface/EdgeCollapse.h:
// Garland & Heckbert quadrics, every collapse checked locally: link condition, valences, normal
// turn, triangle shape). Runs after the smoothing and after the level set, so a .vdb is
// unchanged. Every surviving vertex keeps its position, normal and velocity bit for bit; the
// vertex arrays are compacted in their original order (the survivors are a subsequence of the
// input's vertices) and the surviving triangles keep their input order.
// Deterministic and independent of the thread count (parallel over spatial cells). No OpenVDB here.
#pragma once

#include "core/StageTimer.h"
#include "surface/Mesh.h"

#include <cstddef>

namespace aniso {

struct MeshDecimationSettings {
    /// Largest error a collapse may introduce, world units (EdgeCollapseSettings::maxError): the
    /// area-weighted root mean squared distance of a surviving vertex to the planes of the input
    /// triangles around the input vertices collapsed onto it (itself among them). 0: off (the
    /// mesh stays bit for bit as it is). resolveSettings sets it from
    /// SurfaceSettings::decimationErrorVoxels (voxels) x the voxel size.
    double maxError = 0;
};

struct MeshDecimationReport {
    std::size_t trianglesBefore = 0, trianglesAfter = 0;
    std::size_t verticesBefore = 0, verticesAfter = 0;
    std::size_t collapses = 0;       ///< half-edge collapses done
    std::size_t lockedVertices = 0;  ///< never free to move (near cell faces in every pass, or not manifold)
};

/// Decimates `mesh` in place (vertices, normals, velocities and triangles); nothing when
/// settings.maxError <= 0 or the mesh has no triangles; nothing near a vertex that is not a
/// closed oriented manifold's (collapseEdges). Where the input is one, the result is closed,
/// oriented and a 2-manifold, has no two triangles on the same vertices, keeps
/// every component (droplet) with at least 4 vertices, and no collapse made a triangle face
/// against its vertices' normals, flip, turn by more than 30 degrees or get thin. Stage
/// "decimate" on `timer`.
MeshDecimationReport decimateMesh(TriangleMesh& mesh, const MeshDecimationSettings& settings, StageTimer& timer);

/// The same without a timer.
MeshDecimationReport decimateMesh(TriangleMesh& mesh, const MeshDecimationSettings& settings);

}  // namespace aniso
