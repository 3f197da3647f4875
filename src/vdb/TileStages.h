// The stages of one tile (vdb/TiledSurface.h), shared by the tiled pipeline (TiledSurface.cc)
// and the farm's one-tile tasks (vdb/TilePartial.h). Included only by src/vdb.
#pragma once

#include "core/ParticleFrame.h"
#include "core/StageTimer.h"
#include "core/TileParticleSource.h"
#include "io/MeshSpill.h"
#include "surface/FieldSplats.h"
#include "surface/Mesh.h"
#include "surface/SurfaceSettings.h"
#include "vdb/SurfacePipeline.h"
#include "vdb/TiledSurface.h"

#include <openvdb/openvdb.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <unordered_map>
#include <vector>

namespace aniso::tiles {

constexpr int kLeafDim = 8;
constexpr std::int64_t kOpen = std::int64_t(1) << 30;  // an open side of an outermost tile, voxels

using openvdb::Coord;
using openvdb::CoordBBox;

/// One tile: its voxel box [lo, hi) per axis (whole leaves; +-kOpen on open sides).
struct Tile {
    std::array<std::int64_t, 3> lo, hi;
    bool contains(const std::array<std::int64_t, 3>& c) const {
        for (int a = 0; a < 3; ++a)
            if (c[a] < lo[a] || c[a] >= hi[a]) return false;
        return true;
    }
    /// The box grown by `margin` voxels, as an OpenVDB box (clamped to +-kOpen).
    CoordBBox bbox(std::int64_t margin = 0) const {
        Coord a, b;
        for (int i = 0; i < 3; ++i) {
            a[i] = int(std::max(lo[i] - margin, -kOpen));
            b[i] = int(std::min(hi[i] + margin, kOpen) - 1);
        }
        return CoordBBox(a, b);
    }
    /// Whether world position x lies within `halo` world units of the box (voxel i centred at i voxel).
    bool near(const Vec3d& x, double voxel, double halo) const {
        for (int a = 0; a < 3; ++a)
            if (!nearOnAxis(a, x[a], voxel, halo)) return false;
        return true;
    }
    /// Whether coordinate x along axis a lies within `halo` world units of the box's extent on it.
    bool nearOnAxis(int a, double x, double voxel, double halo) const {
        if (lo[a] > -kOpen && x < (double(lo[a]) - 0.5) * voxel - halo) return false;
        if (hi[a] < kOpen && x > (double(hi[a]) - 0.5) * voxel + halo) return false;
        return true;
    }
};

/// The tile of every voxel (lo -kOpen, hi +kOpen on every axis).
inline Tile wholeSpace() { return Tile{{-kOpen, -kOpen, -kOpen}, {kOpen, kOpen, kOpen}}; }

/// Tile t with its bounded sides moved out by `voxels` (a multiple of 8 keeps it leaf-aligned).
inline Tile grown(Tile t, std::int64_t voxels) {
    for (int a = 0; a < 3; ++a) {
        if (t.lo[a] > -kOpen) t.lo[a] -= voxels;
        if (t.hi[a] < kOpen) t.hi[a] += voxels;
    }
    return t;
}

/// The voxel (index) whose cell holds world coordinate x.
std::int64_t voxelOf(double x, double voxel);

/// The tiles of `frame` (x fastest): the leaves its particles' voxels span, cut into counts.n[a]
/// runs of whole leaves along each axis, the outermost sides open.
std::vector<Tile> makeTiles(const ParticleFrame& frame, double voxel, const TileCounts& counts);
std::vector<Tile> makeTiles(const TileParticleSource& particles, double voxel, const TileCounts& counts);

/// The two corners of the particles' bounding box (lowest, highest): every reduction of the
/// tiles over the positions (makeTiles, frameLattice, particleMeshOrigin: minima and maxima, of
/// the coordinates or of their voxels, monotonic in them) gives the same from these two.
std::vector<Vec3d> boundingCorners(const TileParticleSource& particles);

/// Copies the leaves of `src` whose origin lies in `box` (a box of whole leaves) into `dst`, and,
/// with `tiles`, its tiles clipped to `box` (those holding the background inactive excepted).
template <typename GridT>
void copyBox(const GridT& src, GridT& dst, const CoordBBox& box, bool tiles) {
    using TreeT = typename GridT::TreeType;
    using LeafT = typename TreeT::LeafNodeType;
    for (auto it = src.tree().cbeginLeaf(); it; ++it)
        if (box.isInside(it->origin())) dst.tree().addLeaf(new LeafT(*it));
    if (!tiles) return;
    auto it = src.tree().cbeginValueAll();
    it.setMaxDepth(TreeT::ValueAllCIter::LEAF_DEPTH - 1);
    for (; it; ++it) {
        if (!it.isTileValue() || (!it.isValueOn() && *it == src.background())) continue;
        CoordBBox b;
        it.getBoundingBox(b);
        if (box.isInside(b)) {
            dst.tree().addTile(it.getLevel(), b.min(), *it, it.isValueOn());
        } else {
            b.intersect(box);
            if (!b.empty()) dst.tree().fill(b, *it, it.isValueOn());
        }
    }
}

/// The float bits of a vertex: its identity across tiles (see the header).
struct VertexKey {
    std::uint32_t b[3];
    bool operator==(const VertexKey& o) const { return b[0] == o.b[0] && b[1] == o.b[1] && b[2] == o.b[2]; }
};
struct VertexKeyHash {
    std::size_t operator()(const VertexKey& k) const {
        std::uint64_t h = 1469598103934665603ull;
        for (std::uint32_t v : k.b) h = (h ^ v) * 1099511628211ull;
        return std::size_t(h);
    }
};
inline VertexKey keyOf(const Vec3f& v) {
    VertexKey k;
    std::memcpy(k.b, v.data(), sizeof k.b);
    return k;
}

/// The merged mesh (index space) and, per vertex, the tile that added it (the owner of one of its
/// triangles: the vertex lies within 2 cells of that tile's box, plus what the smoothing moved it).
struct MergedMesh {
    TriangleMesh mesh;
    std::vector<int> vertexTile;
    std::unordered_map<VertexKey, std::uint32_t, VertexKeyHash> index;  ///< unsmoothed bits -> vertex
    /// Vertices moved out of `mesh` (to a MeshSpill, io/MeshSpill.h): mesh.vertices[i] is vertex
    /// flushedVertices + i, and the triangles of `mesh` are those added since.
    std::size_t flushedVertices = 0;
};

/// Stage A on the particles near box `t` (box + halo): the colour field's leaves and tiles of
/// `t` into `density` (created when null); the counts of box `own` (within t) into
/// `nearSurface` and `report`. The memory guard gets what `residentBytes` (the process as the
/// tiles started; NaN: the model's base plus what `particles` holds) and `density` leave of the limit.
void fieldOfTile(const TileParticleSource& particles, const ResolvedSettings& settings, const Tile& t, const Tile& own,
                 const SplatLattice& lattice, const TileHalo& halo, StageTimer& timer,
                 openvdb::FloatGrid::Ptr& density, std::size_t& nearSurface, TileReport& report,
                 double residentBytes);

/// Stage B of tile t from `density` (which must hold the colour field of t plus
/// halo.meshMarginVoxels): its triangles into `merged` (index space relative to `origin`,
/// welded by their unsmoothed vertices), its level set leaves into `surface` (with the level set).
void meshOfTile(const openvdb::FloatGrid& density, const ResolvedSettings& s, const Tile& t, int index,
                const openvdb::Coord& origin, const TileHalo& halo, StageTimer& timer, MergedMesh& merged,
                openvdb::FloatGrid::Ptr& surface);

/// Stage C of tile t: `v` on the band leaves of `surface` in its box into result.grids->velocity,
/// and at the vertices of result.mesh (world units) that merged.vertexTile gives to `index`.
void velocityOfTile(const TileParticleSource& particles, const ResolvedSettings& s, const Tile& t, int index,
                    const TileHalo& halo, const MergedMesh& merged, const openvdb::FloatGrid* surface,
                    StageTimer& timer, SurfaceResult& result, TileReport& report);

/// Throws UsageError for what is not tiled: zhu-bridson (one level set per particle sphere) and
/// voxels below OpenVDB's smallest.
void requireTileable(const ResolvedSettings& settings);

/// Appends the mesh of `merged` to `spill` and empties it (keeping the weld index: later tiles
/// refer to its vertices by their merged number).
void flushToSpill(MergedMesh& merged, MeshSpill& spill);

/// How far (voxels, per axis) a vertex lies at most from the cell of the centroid of a triangle
/// it belongs to (unsmoothed: volumeToMesh's polygons, within a leaf even when adaptive), with slack.
constexpr std::int64_t kWeldReachVoxels = 16;

/// Drops from merged.index the vertices that no tile after tile `done` can weld to: those whose
/// cell lies farther than kWeldReachVoxels from the box of every later tile (of `tiles`, the
/// counts.n grid of makeTiles). What stays is the vertices near the faces still to be meshed.
void pruneWeldIndex(MergedMesh& merged, const std::vector<Tile>& tiles, const TileCounts& counts, std::size_t done,
                    const openvdb::Coord& origin);

/// Ends `spill` (an index-space mesh relative to `origin`): its vertices read back in world
/// units as indexMeshToWorld (vdb/MeshField.h) would move them.
void finishSpill(MeshSpill& spill, const openvdb::math::Transform& transform, const openvdb::Coord& origin);

/// The frame's neighbour lattice, shared by every tile (surface/FieldSplats.h). Throws InputError.
SplatLattice frameLattice(const TileParticleSource& particles, const ResolvedSettings& settings);

/// Adds the triangles of `tile` (index-space mesh, smoothed; `unsmoothed` its vertices as meshed)
/// whose centroid's cell lies in `t` to `out`, welding vertices by their unsmoothed bits; a new
/// vertex takes its normal and velocity (where `tile` has them) and the tile `tileIndex`.
void addOwnedTriangles(const TriangleMesh& tile, const std::vector<Vec3f>& unsmoothed, const Tile& t, int tileIndex,
                       const openvdb::Coord& origin, MergedMesh& out);

}  // namespace aniso::tiles
