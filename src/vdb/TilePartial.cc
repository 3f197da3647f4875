#include "vdb/TilePartial.h"

#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "vdb/MeshField.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/TileStages.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>

namespace aniso {

namespace {

using tiles::Tile;

/// The mesh piece's header (then vertices, normals when hasNormals, unsmoothed, velocities when hasVelocities,
/// triangles as uint32 x3).
struct PieceHeader {
    char magic[16] = {'A', 'N', 'I', 'S', 'O', '_', 'T', 'I', 'L', 'E', '_', 'M', 'E', 'S', 'H', '1'};
    std::uint64_t settingsHash = 0;
    std::int32_t index = 0, count = 0;
    std::uint64_t vertices = 0, triangles = 0;
    std::uint32_t hasVelocities = 0, hasNormals = 0;
};
static_assert(sizeof(PieceHeader) == 56, "the piece header's layout");
const PieceHeader kPieceMagic;

template <typename T>
void writeArray(AtomicFile& out, const std::vector<T>& v) {
    if (!v.empty()) out.write(v.data(), v.size() * sizeof(T));
}

void writeMeshPiece(const std::string& path, const TilePartialId& id, const TriangleMesh& mesh,
                    const std::vector<Vec3f>& unsmoothed) {
    PieceHeader h;
    h.settingsHash = id.settingsHash;
    h.index = id.index, h.count = id.count;
    h.vertices = mesh.vertices.size(), h.triangles = mesh.triangles.size();
    h.hasVelocities = !mesh.velocities.empty();
    h.hasNormals = !mesh.normals.empty();
    AtomicFile out(path);
    out.write(&h, sizeof h);
    writeArray(out, mesh.vertices);
    writeArray(out, mesh.normals);
    writeArray(out, unsmoothed);
    writeArray(out, mesh.velocities);
    writeArray(out, mesh.triangles);
    out.commit();
}

void writeGrids(const std::string& path, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta) {
    AtomicFile out(path);
    try {
        openvdb::io::File file(out.tempPath());
        file.write(grids, meta);
        file.close();
    } catch (const openvdb::Exception& e) {
        throw OutputError(path + ": cannot write: " + e.what());
    }
    out.commit();
}

}  // namespace

TilePartialPaths tilePartialPaths(const std::string& output, int index, int count) {
    const std::string stem = output + ".tile" + std::to_string(index) + "of" + std::to_string(count);
    return {stem + ".vdb", stem + ".mesh"};
}

std::uint64_t tileSettingsHash(const std::string& text) {
    std::uint64_t h = 1469598103934665603ull;
    for (const unsigned char c : text) h = (h ^ c) * 1099511628211ull;
    return h;
}

TileReport writeTilePartial(const ParticleFrame& frame, const ResolvedSettings& s, const TileCounts& counts,
                            const TilePartialId& id, const TilePartialPaths& paths, StageTimer& timer) {
    return writeTilePartial(FrameParticles(frame), s, counts, id, paths, timer);
}

TileReport writeTilePartial(const TileParticleSource& particles, const ResolvedSettings& s, const TileCounts& counts,
                            const TilePartialId& id, const TilePartialPaths& paths, StageTimer& timer) {
    if (id.count != counts.total() || id.index < 0 || id.index >= id.count)
        throw UsageError("tile " + std::to_string(id.index) + "/" + std::to_string(id.count) + ": must be I/N with N = " +
                         std::to_string(counts.total()) + " (the tiles' count) and I in 0.." +
                         std::to_string(counts.total() - 1));
    tiles::requireTileable(s);
    openvdb::initialize();
    TileReport report;
    report.index = id.index;
    const TileHalo halo = tileHalo(s);
    TriangleMesh piece;
    std::vector<Vec3f> unsmoothed;
    openvdb::FloatGrid::Ptr density, surface;
    openvdb::Vec3SGrid::Ptr velocity;
    std::size_t nearSurface = 0;
    const openvdb::Coord origin =
        particles.empty() ? openvdb::Coord() : particleMeshOrigin(tiles::boundingCorners(particles), s.voxelSize);
    if (!particles.empty()) {
        const Tile t = tiles::makeTiles(particles, s.voxelSize, counts)[std::size_t(id.index)];
        for (int a = 0; a < 3; ++a) report.box[2 * a] = t.lo[a], report.box[2 * a + 1] = t.hi[a];
        const SplatLattice lattice = tiles::frameLattice(particles, s);
        // A. The colour field of the box and of the mesh margin around it, in one pass.
        openvdb::FloatGrid::Ptr field;
        tiles::fieldOfTile(particles, s, tiles::grown(t, halo.meshMarginVoxels), t, lattice, halo, timer, field,
                           nearSurface, report, std::numeric_limits<double>::quiet_NaN());
        if (field) {
            // B. The mesh piece and the level set of the box.
            tiles::MergedMesh merged;
            tiles::meshOfTile(*field, s, t, id.index, origin, halo, timer, merged, surface);
            unsmoothed.resize(merged.mesh.vertices.size());
            for (const auto& [key, v] : merged.index) std::memcpy(unsmoothed[v].data(), key.b, sizeof key.b);
            // C. Velocities at the piece's vertices (world units as the piece alone would have
            // them) and on the band of the box.
            if (s.buildVelocities && particles.hasVelocity()) {
                SurfaceResult world;
                world.grids = std::make_shared<SurfaceGrids>();
                world.mesh = merged.mesh;
                indexMeshToWorld(world.mesh, field->transform(), origin);
                world.mesh.velocities.assign(world.mesh.vertices.size(), Vec3f::Zero());
                tiles::velocityOfTile(particles, s, t, id.index, halo, merged, surface.get(), timer, world, report);
                merged.mesh.velocities = std::move(world.mesh.velocities);
                velocity = world.grids->velocity;
            }
            piece = std::move(merged.mesh);
            if (s.buildLevelSet || s.keepColourField) {
                density = field->copyWithNewTree();
                tiles::copyBox(*field, *density, t.bbox(), true);
            }
        }
    }
    auto scope = timer.scope("write tile");
    writeMeshPiece(paths.mesh, id, piece, unsmoothed);
    openvdb::GridPtrVec grids;
    if (surface) grids.push_back(surface);
    if (density) grids.push_back(density);
    if (velocity) grids.push_back(velocity);
    openvdb::MetaMap meta;
    char hash[17];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(id.settingsHash));
    meta.insertMeta("aniso_settings_hash", openvdb::StringMetadata(hash));
    meta.insertMeta("aniso_tile_index", openvdb::Int64Metadata(id.index));
    meta.insertMeta("aniso_tile_count", openvdb::Int64Metadata(id.count));
    meta.insertMeta("aniso_voxel_size", openvdb::DoubleMetadata(s.voxelSize));
    meta.insertMeta("aniso_half_width", openvdb::DoubleMetadata(s.halfWidthVoxels));
    meta.insertMeta("aniso_origin_x", openvdb::Int64Metadata(origin[0]));
    meta.insertMeta("aniso_origin_y", openvdb::Int64Metadata(origin[1]));
    meta.insertMeta("aniso_origin_z", openvdb::Int64Metadata(origin[2]));
    meta.insertMeta("aniso_particles", openvdb::Int64Metadata(std::int64_t(report.ownParticles)));
    meta.insertMeta("aniso_near_surface", openvdb::Int64Metadata(std::int64_t(nearSurface)));
    meta.insertMeta("aniso_active_voxels",
                    openvdb::Int64Metadata(density ? std::int64_t(density->activeVoxelCount()) : 0));
    meta.insertMeta("aniso_leaf_nodes", openvdb::Int64Metadata(std::int64_t(report.ownLeaves)));
    writeGrids(paths.vdb, grids, meta);
    return report;
}

TileMeshPiece readTileMeshPiece(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path + ": cannot open the tile's mesh piece");
    PieceHeader h;
    in.read(reinterpret_cast<char*>(&h), sizeof h);
    if (!in || std::memcmp(h.magic, kPieceMagic.magic, sizeof h.magic) != 0)
        throw InputError(path + ": not a tile mesh piece (vdb_aniso_mesh --tile writes them)");
    TileMeshPiece p;
    p.id = {h.index, h.count, h.settingsHash};
    auto read = [&](auto& v, std::uint64_t n) {
        v.resize(n);
        if (n) in.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof v[0]));
        if (!in) throw InputError(path + ": the tile's mesh piece is cut short");
    };
    read(p.mesh.vertices, h.vertices);
    read(p.mesh.normals, h.hasNormals ? h.vertices : 0);
    read(p.unsmoothed, h.vertices);
    read(p.mesh.velocities, h.hasVelocities ? h.vertices : 0);
    read(p.mesh.triangles, h.triangles);
    for (const auto& tri : p.mesh.triangles)
        for (const std::uint32_t v : tri)
            if (v >= h.vertices) throw InputError(path + ": the tile's mesh piece is damaged (vertex index out of range)");
    if (in.peek() != std::char_traits<char>::eof()) throw InputError(path + ": the tile's mesh piece has trailing bytes");
    return p;
}

}  // namespace aniso
