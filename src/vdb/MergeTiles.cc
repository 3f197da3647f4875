#include "vdb/MergeTiles.h"

#include "core/Errors.h"
#include "core/FileProblem.h"
#include "vdb/MeshField.h"
#include "vdb/MeshLevelSet.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/TileStages.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <cstdio>
#include <functional>
#include <utility>

namespace aniso {

namespace {

std::string hex(std::uint64_t h) {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
    return text;
}

std::int64_t intMeta(const openvdb::MetaMap& m, const std::string& name, const std::string& path) {
    const auto v = m.getMetadata<openvdb::Int64Metadata>(name);
    if (!v) throw InputError(path + ": not a tile partial (no " + name + " metadata; vdb_aniso_mesh --tile writes them)");
    return v->value();
}

/// The file metadata and, with `withGrids`, the grids of a partial's .vdb. Throws InputError
/// naming `which` (frame and tile) and the file.
std::pair<openvdb::MetaMap::Ptr, openvdb::GridPtrVecPtr> readVdb(const std::string& path, const std::string& which,
                                                                 bool withGrids) {
    try {
        openvdb::io::File file(path);
        file.open(false);
        return {file.getMetadata(), withGrids ? file.getGrids() : nullptr};
    } catch (const openvdb::Exception& e) {
        throw InputError(which + ": " + path + ": cannot read the tile's .vdb: " + e.what());
    }
}

/// The file metadata of partial `i`'s .vdb, checked against the run: InputError otherwise.
openvdb::MetaMap::Ptr checkedHeader(const TilePartialPaths& p, int i, int n, std::uint64_t hash, const std::string& frame) {
    const std::string which = frame + ": tile " + std::to_string(i) + " of " + std::to_string(n);
    for (const std::string& path : {p.mesh, p.vdb})
        if (const std::string problem = missingFileProblem(path); !problem.empty())
            throw InputError(which + ": partial missing: " + path + ": " + problem + " (run its --tile " + std::to_string(i) + "/" +
                             std::to_string(n) + " task first)");
    const openvdb::MetaMap::Ptr meta = readVdb(p.vdb, which, false).first;
    const auto stored = meta->getMetadata<openvdb::StringMetadata>("aniso_settings_hash");
    if (!stored) throw InputError(which + ": " + p.vdb + ": not a tile partial (no aniso_settings_hash metadata)");
    if (stored->value() != hex(hash))
        throw InputError(which + ": " + p.vdb + ": written with other settings (settings hash " + stored->value() +
                         ", this run's " + hex(hash) + "): re-run the tile with this command line");
    if (intMeta(*meta, "aniso_tile_index", p.vdb) != i || intMeta(*meta, "aniso_tile_count", p.vdb) != n)
        throw InputError(which + ": " + p.vdb + ": is tile " + std::to_string(intMeta(*meta, "aniso_tile_index", p.vdb)) +
                         " of " + std::to_string(intMeta(*meta, "aniso_tile_count", p.vdb)));
    return meta;
}

/// `dst` (made by `create` on first use) gets every leaf (and, with `withTiles`, tile) of `base`.
template <typename GridT>
void addAll(const openvdb::GridBase::Ptr& base, typename GridT::Ptr& dst, bool withTiles,
            const std::function<typename GridT::Ptr(const GridT&)>& create) {
    const auto src = openvdb::gridPtrCast<GridT>(base);
    if (!src) return;
    if (!dst) dst = create(*src);
    tiles::copyBox(*src, *dst, tiles::wholeSpace().bbox(), withTiles);
}

}  // namespace

SurfaceResult mergeTilePartials(const std::vector<TilePartialPaths>& partials, std::uint64_t settingsHash,
                                const std::string& frame, StageTimer& timer) {
    openvdb::initialize();
    const int n = int(partials.size());
    std::vector<openvdb::MetaMap::Ptr> headers;
    {
        auto scope = timer.scope("read tiles");
        for (int i = 0; i < n; ++i) headers.push_back(checkedHeader(partials[std::size_t(i)], i, n, settingsHash, frame));
    }
    const openvdb::MetaMap& first = *headers.front();
    const openvdb::Coord origin(int(intMeta(first, "aniso_origin_x", partials[0].vdb)),
                                int(intMeta(first, "aniso_origin_y", partials[0].vdb)),
                                int(intMeta(first, "aniso_origin_z", partials[0].vdb)));
    const double voxel = first.metaValue<double>("aniso_voxel_size");
    SurfaceResult result;
    result.grids = std::make_shared<SurfaceGrids>();
    SurfaceGrids& g = *result.grids;
    tiles::MergedMesh merged;
    // Fresh grids with the pipeline's names, classes and transform: a read grid carries the
    // file's statistics metadata, which the frame's .vdb must not.
    const auto transform = surfaceTransform(voxel);
    for (int i = 0; i < n; ++i) {
        const TilePartialPaths& p = partials[std::size_t(i)];
        TileMeshPiece piece;
        openvdb::GridPtrVecPtr grids;
        {
            auto scope = timer.scope("read tiles");
            const std::string which = frame + ": tile " + std::to_string(i) + " of " + std::to_string(n);
            piece = readTileMeshPiece(p.mesh);
            if (piece.id.settingsHash != settingsHash || piece.id.index != i || piece.id.count != n)
                throw InputError(which + ": " + p.mesh + ": is not the mesh piece of this tile and settings (the .vdb beside it is)");
            grids = readVdb(p.vdb, which, true).second;
        }
        auto scope = timer.scope("tile merge");
        for (const openvdb::GridBase::Ptr& grid : *grids) {
            const std::string name = grid->getName();
            if (name == "density")
                addAll<openvdb::FloatGrid>(grid, g.density, true, [&](const openvdb::FloatGrid&) {
                    auto d = openvdb::FloatGrid::create(0.0f);
                    d->setTransform(transform->copy());
                    d->setGridClass(openvdb::GRID_FOG_VOLUME);
                    d->setName("density");
                    return d;
                });
            else if (name == "surface")
                addAll<openvdb::FloatGrid>(grid, g.surface, false, [&](const openvdb::FloatGrid& src) {
                    auto s = openvdb::FloatGrid::create(src.background());
                    s->setTransform(transform->copy());
                    s->setGridClass(openvdb::GRID_LEVEL_SET);
                    s->setName("surface");
                    return s;
                });
            else if (name == "v")
                addAll<openvdb::Vec3SGrid>(grid, g.velocity, false, [&](const openvdb::Vec3SGrid&) {
                    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
                    v->setTransform(transform->copy());
                    v->setName("v");
                    v->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
                    return v;
                });
        }
        tiles::addOwnedTriangles(piece.mesh, piece.unsmoothed, tiles::wholeSpace(), i, origin, merged);
        const openvdb::MetaMap& m = *headers[std::size_t(i)];
        result.particles += std::size_t(intMeta(m, "aniso_particles", p.vdb));
        result.nearSurfaceParticles += std::size_t(intMeta(m, "aniso_near_surface", p.vdb));
        result.activeVoxels += std::size_t(intMeta(m, "aniso_active_voxels", p.vdb));
        result.leafNodes += std::size_t(intMeta(m, "aniso_leaf_nodes", p.vdb));
    }
    auto scope = timer.scope("tile merge");
    if (g.surface) {
        openvdb::tools::signedFloodFill(g.surface->tree());
        openvdb::tools::pruneLevelSet(g.surface->tree());
    } else if (g.density) {  // no surface in any tile: the empty level set, as the pipeline's
        g.surface = meshToSurfaceLevelSet(TriangleMesh(), origin, *g.density, 0.5, first.metaValue<double>("aniso_half_width"));
    }
    result.mesh = std::move(merged.mesh);
    indexMeshToWorld(result.mesh, *transform, origin);
    return result;
}

}  // namespace aniso
