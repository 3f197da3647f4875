// Stage 5: the iso-surface of a field as a triangle mesh, and its narrow-band level set.
#pragma once

#include "surface/Mesh.h"

#include <openvdb/openvdb.h>

namespace aniso {

/// Meshes `grid` at `isoValue` with openvdb::tools::volumeToMesh. Inside follows the grid
/// class: below iso for GRID_LEVEL_SET, above iso for a fog volume. Quads are split into
/// triangles, wound counter-clockwise seen from outside; with `withNormals`, per-vertex normals
/// are area-weighted face normals (computeVertexNormals); without (the mesh smoothing will
/// replace them anyway) mesh.normals stays empty.
TriangleMesh meshIsoSurface(const openvdb::FloatGrid& grid, double isoValue, double adaptivity,
                            bool withNormals = true);

/// The narrow-band signed distance of the iso-surface `phi = isoValue` of a fog volume:
/// GRID_LEVEL_SET, negative inside (phi > iso), named "surface", `halfWidthVoxels` voxels on
/// each side. The band is the voxels within halfWidth of a crossing of the iso value between
/// face neighbours (found in index space); distances come from OpenVDB's fast sweeping
/// (tools::fogToSdf) on the fog values there: an Eikonal solution whose zero crossing is the
/// mesh's (both interpolate linearly between voxel centres). About 3x faster than
/// tools::meshToVolume on the mesh, within 0.35 voxel of it (measured).
openvdb::FloatGrid::Ptr fogToSurfaceLevelSet(const openvdb::FloatGrid& fog, double isoValue, double halfWidthVoxels);

}  // namespace aniso
