// One tile of a frame as a farm task: `vdb_aniso_mesh --tiles NxMxK --tile I/N` computes tile I
// only and writes its partial result; the merge (vdb/MergeTiles.h) assembles the frame.
//
// A partial is two files, each written atomically (cache/AtomicFile.h), the mesh piece first:
//   STEM.mesh  the tile's triangles (those whose centroid's cell lies in its box, as
//              reconstructSurfaceTiled keeps them), in index space relative to the frame's
//              origin (particleMeshOrigin, vdb/MeshField.h), smoothed, with normals, velocities
//              (when the run has them) and every vertex's unsmoothed position: the bits
//              volumeToMesh computed from the voxel values of its edge, the same in every tile,
//              by which the merge welds the pieces (no duplicated vertex at a tile face).
//              Binary, little-endian: the header below, then the arrays (float32 x3 each).
//   STEM.vdb   the tile's grids restricted to its box, full float: `surface` (the level set's
//              leaves, not flood-filled), `density` (the raw colour field phi, not the fog)
//              and `v`, and file metadata: aniso_tile_index, aniso_tile_count,
//              aniso_settings_hash, aniso_voxel_size, aniso_half_width, aniso_origin_{x,y,z} and the counts
//              (aniso_particles, aniso_near_surface, aniso_active_voxels, aniso_leaf_nodes).
// Both carry the run's settings hash, so the merge refuses a partial of other settings.
//
// A tile task needs the whole frame's bounds (the tiles and the neighbour lattice are the frame's):
// from a frame in memory, or from one pass over an H5Part cache's positions, which then reads only
// the tile's particles and halo (core/TileParticleSource.h). It computes stages A-C
// (vdb/TiledSurface.h) for its box only: stage A once, on the box grown by the mesh margin (plus
// the field halo), so its cost is one tile with a wider halo.
#pragma once

#include "core/ParticleFrame.h"
#include "core/StageTimer.h"
#include "core/TileParticleSource.h"
#include "surface/Mesh.h"
#include "surface/SurfaceSettings.h"
#include "vdb/TiledSurface.h"

#include <cstdint>
#include <string>
#include <vector>

namespace aniso {

/// Which tile a partial is, and of which run.
struct TilePartialId {
    int index = 0;                   ///< 0 .. count - 1 (x fastest, as TileReport::index)
    int count = 1;                   ///< the frame's tiles (TileCounts::total())
    std::uint64_t settingsHash = 0;  ///< of everything that changes the output (tileSettingsHash)
};

/// The two files of a partial.
struct TilePartialPaths {
    std::string vdb;   ///< the grids
    std::string mesh;  ///< the mesh piece
};

/// The partial of tile `index` of `count` of the frame whose output is `output` (any of its
/// .vdb/.obj/.ply paths): OUTPUT.tileIofN.vdb and OUTPUT.tileIofN.mesh, beside it.
TilePartialPaths tilePartialPaths(const std::string& output, int index, int count);

/// FNV-1a, 64 bits, of `text`: the settings hash of a run described by `text`.
std::uint64_t tileSettingsHash(const std::string& text);

/// Tile id.index of `frame` cut into `counts` (id.count must be counts.total()): the grids of its
/// box and its mesh piece, as reconstructSurfaceTiled computes them, written to `paths` (see the
/// file comment). Returns what the tile did. Throws UsageError for a bad id and for what
/// reconstructSurfaceTiled refuses, OutputError when a file cannot be written.
TileReport writeTilePartial(const ParticleFrame& frame, const ResolvedSettings& settings, const TileCounts& counts,
                            const TilePartialId& id, const TilePartialPaths& paths, StageTimer& timer);

/// The same from `particles`: a source that reads the frame tile by tile (cache/H5PartTileReader.h)
/// reads only this tile's particles and its halo, never the frame whole.
TileReport writeTilePartial(const TileParticleSource& particles, const ResolvedSettings& settings, const TileCounts& counts,
                            const TilePartialId& id, const TilePartialPaths& paths, StageTimer& timer);

/// A mesh piece as read back (index space, see the file comment).
struct TileMeshPiece {
    TilePartialId id;
    TriangleMesh mesh;                ///< smoothed vertices, normals, velocities (or none), triangles
    std::vector<Vec3f> unsmoothed;    ///< per vertex: its position as meshed, the weld key
};

/// Reads a mesh piece. Throws InputError naming the file when it is missing, cut or not a piece.
TileMeshPiece readTileMeshPiece(const std::string& path);

}  // namespace aniso
