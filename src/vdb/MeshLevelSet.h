// The narrow-band signed distance to a triangle mesh held in a grid's index space: the level
// set whose zero is the (smoothed) output mesh.
#pragma once

#include "core/Interruption.h"
#include "surface/Mesh.h"

#include <openvdb/openvdb.h>

namespace aniso {

/// The signed distance to `indexMesh` on a narrow band: GRID_LEVEL_SET named "surface",
/// negative inside, world units, active where |d| < halfWidthVoxels voxels, exactly -w / +w
/// (w = halfWidthVoxels * voxel) beyond, background w, in the transform of `side`.
///
/// `indexMesh` lies in the index space of `side`, relative to `origin`: vertex v is at index
/// coordinates origin + vertices[v] (voxel units; meshIsoSurfaceInIndexSpace gives such meshes,
/// and smoothMesh keeps them there), triangles counter-clockwise seen from outside, one outward
/// normal per vertex. Everything is computed in these local coordinates, so the grid is the same
/// far from the world origin (no float32 world positions).
///
/// Method (linear in the band, leaf by leaf in parallel, bit-identical for any thread count):
///  1. seeds: every voxel within 1 voxel of a triangle gets its exact closest point on the mesh
///     (Ericson's closest point on a triangle, over the triangles near the voxel's leaf);
///  2. a vector distance transform outwards, ceil(halfWidth - 1) shells: a voxel takes the
///     nearest of its 26 neighbours' closest points (vdb/ShellBlocks: a leaf at a time in a
///     padded dense block) (within 0.35 voxel of the Euclidean distance
///     on a sphere of 22.5 voxels; |grad| within 10 % of 1 on 97-99 % of the band);
///  3. the sign: for seeds from the mesh (the face normal, or the vertex normals interpolated at
///     the closest point on an edge or corner), for the rest (and ambiguous seeds) from `side`:
///     inside where side > isoValue for a fog volume, side < isoValue for a level set (the
///     field the mesh came from; the smoothing moves the surface well under a voxel from it).
/// An empty mesh gives an empty level set (background +w). `interrupt` (optional) is asked per
/// range of leaves of the seeds and per leaf of the shells: throws Interrupted.
openvdb::FloatGrid::Ptr meshToSurfaceLevelSet(const TriangleMesh& indexMesh, const openvdb::Coord& origin,
                                              const openvdb::FloatGrid& side, double isoValue,
                                              double halfWidthVoxels, const InterruptQuery* interrupt = nullptr);

}  // namespace aniso
