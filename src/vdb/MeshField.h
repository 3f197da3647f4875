// Stage 6: the iso-surface of a field as a triangle mesh, in world units or in index space.
#pragma once

#include "surface/Mesh.h"

#include <openvdb/openvdb.h>

#include <Eigen/Core>

#include <vector>

namespace aniso {

/// Meshes `grid` at `isoValue` as openvdb::tools::volumeToMesh does (at adaptivity 0 with the leaf
/// mesher, vdb/LeafMesher.h: the same mesh). Inside follows the grid
/// class: below iso for GRID_LEVEL_SET, above iso for a fog volume. Quads are split into
/// triangles, wound counter-clockwise seen from outside; with `withNormals`, per-vertex normals
/// are area-weighted face normals (computeVertexNormals); without (the mesh smoothing will
/// replace them anyway) mesh.normals stays empty. Computed in index space and moved to world
/// units by indexMeshToWorld (mesh.origin set far from the world origin).
TriangleMesh meshIsoSurface(const openvdb::FloatGrid& grid, double isoValue, double adaptivity,
                            bool withNormals = true);

/// The origin of a grid's index-space meshes: the centre of its active voxels' bounding box
/// (index coordinates; (0,0,0) for an empty grid). Shifting the grid by whole voxels shifts it
/// by the same, so the meshes relative to it are the same numbers.
openvdb::Coord indexMeshOrigin(const openvdb::FloatGrid& grid);

/// The origin of the index-space meshes of a field rasterised from particles at `positions`
/// (world units) on voxels of `voxel` world units centred at whole multiples of it: the centre
/// of the bounding box of the particles' voxels ((0,0,0) for none). Known before any field
/// exists, so every tile of a frame (vdb/TiledSurface.h, vdb/TilePartial.h) meshes relative to
/// it; shifting the particles by whole voxels shifts it by the same.
openvdb::Coord particleMeshOrigin(const std::vector<Eigen::Vector3d>& positions, double voxel);

/// meshIsoSurface (without normals) in the index space of `grid` relative to `origin`: vertex v
/// lies at index coordinates origin + vertices[v], voxel units. Small numbers wherever the grid
/// lies: exact far from the world origin, where float32 world positions are not.
TriangleMesh meshIsoSurfaceInIndexSpace(const openvdb::FloatGrid& grid, double isoValue, double adaptivity,
                                        const openvdb::Coord& origin);

/// Moves a mesh from index space relative to `origin` to world units: mesh.origin becomes the
/// world position of `origin` when the mesh lies far from the world origin (else zero), and
/// vertex = float32(transform.indexToWorld(origin + vertex) - mesh.origin), computed in double.
/// Normals and velocities stay.
void indexMeshToWorld(TriangleMesh& mesh, const openvdb::math::Transform& transform, const openvdb::Coord& origin);

/// indexMeshToWorld in two parts, for a mesh not held whole (io/MeshSpill.h): the mesh.origin of
/// an index-space mesh whose vertices span [lo, hi] (component-wise least and greatest; zero
/// for no vertices), world units ...
Eigen::Vector3d meshWorldShift(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const openvdb::math::Transform& transform,
                               const openvdb::Coord& origin);
/// meshWorldShift of the n index-space vertices at `vertices` (their bounds taken here).
Eigen::Vector3d meshWorldShift(const Eigen::Vector3f* vertices, std::size_t n, const openvdb::math::Transform& transform,
                               const openvdb::Coord& origin);
/// ... and n vertices moved in place: float32(transform.indexToWorld(origin + vertex) - shift).
void indexVerticesToWorld(Eigen::Vector3f* vertices, std::size_t n, const openvdb::math::Transform& transform,
                          const openvdb::Coord& origin, const Eigen::Vector3d& shift);

}  // namespace aniso
