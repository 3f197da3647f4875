// Stage 6, the default case: the iso-surface of a float grid at adaptivity 0, meshed by walking
// the grid's leaves once, the same mesh as openvdb::tools::VolumeToMesh (same vertices, same
// polygons, same order) at a fraction of its work.
#pragma once

#include "surface/Mesh.h"

#include <openvdb/openvdb.h>

#include <optional>

namespace aniso {

/// The mesh openvdb::tools::VolumeToMesh(isoValue, 0) makes of `grid` in its index space relative
/// to `origin` (vertex v at index coordinates origin + vertices[v], voxel units), every polygon
/// reversed (counter-clockwise seen from outside) and each quad split into the triangles
/// (q0, q2, q1), (q0, q3, q2), in VolumeToMesh's order; mesh.normals stays empty.
///
/// VolumeToMesh's rule, reproduced here: every voxel cell (corners i..i+1, j..j+1, k..k+1) whose
/// corners are not all on one side of iso gets one point per marching-cubes edge group
/// (VolumeToMesh's sEdgeGroupTable, its ambiguous cells resolved as it does), at the mean of the
/// group's edge crossings; every voxel edge that crosses iso gets the quad of the 4 cells around
/// it. Points are numbered leaf by leaf in tree order, cell by cell in leaf order; the same mesh
/// for any thread count.
///
/// Handles leaves, active tiles of one leaf's size (8^3 voxels) and inactive tiles and the
/// background. Returns nothing (the caller then runs VolumeToMesh) where VolumeToMesh's result
/// would depend on what this does not model: larger active tiles, a crossing between two
/// inactive values (VolumeToMesh skips such edges), inactive tiles on the other side of iso
/// from the background next to active tiles, or a non-finite point (VolumeToMesh throws).
std::optional<TriangleMesh> meshLeavesUniform(const openvdb::FloatGrid& grid, double isoValue, const openvdb::Coord& origin);

}  // namespace aniso
