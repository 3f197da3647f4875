// Stage 5: the iso-surface of a field as a triangle mesh, and its narrow-band level set.
#pragma once

#include "surface/Mesh.h"

#include <openvdb/openvdb.h>

namespace aniso {

/// Meshes `grid` at `isoValue` with openvdb::tools::volumeToMesh. Inside follows the grid
/// class: below iso for GRID_LEVEL_SET, above iso for a fog volume. Quads are split into triangles, wound counter-clockwise seen from outside; per-vertex
/// normals are area-weighted face normals.
TriangleMesh meshIsoSurface(const openvdb::FloatGrid& grid, double isoValue, double adaptivity);

/// The narrow-band signed distance of a closed mesh (tools::meshToLevelSet): GRID_LEVEL_SET,
/// negative inside, named "surface", `halfWidthVoxels` voxels on each side.
openvdb::FloatGrid::Ptr meshToSurfaceLevelSet(const TriangleMesh& mesh, const openvdb::math::Transform& transform,
                                              double halfWidthVoxels);

}  // namespace aniso
