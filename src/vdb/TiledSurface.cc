#include "vdb/TiledSurface.h"

#include "vdb/TileStages.h"

#include "core/Errors.h"
#include "core/FreedMemory.h"
#include "core/ResidentPeak.h"
#include "core/ResourceUsage.h"
#include "surface/FieldSplats.h"
#include "surface/EdgeSharpening.h"
#include "surface/MeshSmoothing.h"
#include "surface/SurfaceMemory.h"
#include "io/MeshSpill.h"
#include "vdb/MeshField.h"
#include "vdb/MeshLevelSet.h"
#include "vdb/RasteriseField.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/TileChoice.h"
#include "vdb/VelocityField.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <unordered_map>

namespace aniso {

namespace tiles {

std::int64_t voxelOf(double x, double voxel) { return std::int64_t(std::floor(x / voxel + 0.5)); }

std::int64_t floorDiv(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

/// The tiles: the leaves the particles' voxels span, cut into counts.n[a] runs of whole leaves
/// along each axis (x fastest); the outermost sides open.
std::vector<Tile> tilesOfPositions(const std::vector<Vec3d>& positions, double voxel, const TileCounts& counts) {
    std::array<std::int64_t, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<std::int64_t>::max(), hi[a] = std::numeric_limits<std::int64_t>::min();
    for (const Vec3d& p : positions)
        for (int a = 0; a < 3; ++a) {
            const std::int64_t v = voxelOf(p[a], voxel);
            lo[a] = std::min(lo[a], v), hi[a] = std::max(hi[a], v);
        }
    std::array<std::vector<std::int64_t>, 3> cuts;
    for (int a = 0; a < 3; ++a) {
        const int n = counts.n[a];
        if (n < 1) throw UsageError("tiles: " + std::to_string(n) + " along an axis, must be >= 1");
        const std::int64_t l0 = floorDiv(lo[a], kLeafDim), leaves = floorDiv(hi[a], kLeafDim) - l0 + 1;
        cuts[a].push_back(-kOpen);
        for (int k = 1; k < n; ++k) cuts[a].push_back(kLeafDim * (l0 + leaves * k / n));
        cuts[a].push_back(kOpen);
    }
    std::vector<Tile> tiles;
    for (int z = 0; z < counts.n[2]; ++z)
        for (int y = 0; y < counts.n[1]; ++y)
            for (int x = 0; x < counts.n[0]; ++x) {
                const int i[3] = {x, y, z};
                Tile t;
                for (int a = 0; a < 3; ++a) t.lo[a] = cuts[a][i[a]], t.hi[a] = cuts[a][i[a] + 1];
                tiles.push_back(t);
            }
    return tiles;
}

std::vector<Tile> makeTiles(const ParticleFrame& frame, double voxel, const TileCounts& counts) {
    return tilesOfPositions(frame.position, voxel, counts);
}

std::vector<Vec3d> boundingCorners(const TileParticleSource& particles) {
    if (particles.empty()) return {};
    return {particles.lowest(), particles.highest()};
}

std::vector<Tile> makeTiles(const TileParticleSource& particles, double voxel, const TileCounts& counts) {
    return tilesOfPositions(boundingCorners(particles), voxel, counts);
}

/// The particles near tile `t` (within `halo` world units), in the frame's order.
ParticleFrame tileFrame(const TileParticleSource& particles, const Tile& t, double voxel, double halo) {
    return particles.particlesNear([&t, voxel, halo](const Vec3d& p) { return t.near(p, voxel, halo); });
}

/// The cell (index coordinates) holding index-space point `p` of a mesh relative to `origin`.
std::array<std::int64_t, 3> cellOf(const Vec3f& p, const Coord& origin) {
    return {origin[0] + std::int64_t(std::floor(p[0])), origin[1] + std::int64_t(std::floor(p[1])),
            origin[2] + std::int64_t(std::floor(p[2]))};
}

void addOwnedTriangles(const TriangleMesh& tile, const std::vector<Vec3f>& unsmoothed, const Tile& t, int tileIndex,
                       const Coord& origin, MergedMesh& out) {
    std::vector<std::uint32_t> map(unsmoothed.size(), UINT32_MAX);
    for (const auto& tri : tile.triangles) {
        const Vec3f c = (unsmoothed[tri[0]] + unsmoothed[tri[1]] + unsmoothed[tri[2]]) / 3.0f;
        if (!t.contains(cellOf(c, origin))) continue;
        std::array<std::uint32_t, 3> m;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = tri[k];
            if (map[v] == UINT32_MAX) {
                const auto [it, added] =
                    out.index.emplace(keyOf(unsmoothed[v]), std::uint32_t(out.flushedVertices + out.mesh.vertices.size()));
                if (added) {
                    out.mesh.vertices.push_back(tile.vertices[v]);
                    if (!tile.normals.empty()) out.mesh.normals.push_back(tile.normals[v]);
                    if (!tile.velocities.empty()) out.mesh.velocities.push_back(tile.velocities[v]);
                    out.vertexTile.push_back(tileIndex);
                }
                map[v] = it->second;
            }
            m[k] = map[v];
        }
        out.mesh.triangles.push_back({m[0], m[1], m[2]});
    }
}

/// The triangles of `mesh` whose centroid (of the `unsmoothed` vertices) lies within `cells` cells
/// of tile t, with their vertices and normals: all the level set of the box reads (a voxel's
/// value comes from triangles within its half width + 1 voxels, their vertices within 2 more).
TriangleMesh trianglesNear(const TriangleMesh& mesh, const std::vector<Vec3f>& unsmoothed, const Tile& t, int cells,
                           const Coord& origin) {
    const Tile near = grown(t, cells);
    TriangleMesh out;
    std::vector<std::uint32_t> map(mesh.vertices.size(), UINT32_MAX);
    for (const auto& tri : mesh.triangles) {
        const Vec3f c = (unsmoothed[tri[0]] + unsmoothed[tri[1]] + unsmoothed[tri[2]]) / 3.0f;
        if (!near.contains(cellOf(c, origin))) continue;
        std::array<std::uint32_t, 3> m;
        for (int k = 0; k < 3; ++k) {
            std::uint32_t& v = map[tri[k]];
            if (v == UINT32_MAX) {
                v = std::uint32_t(out.vertices.size());
                out.vertices.push_back(mesh.vertices[tri[k]]);
                out.normals.push_back(mesh.normals[tri[k]]);
            }
            m[k] = v;
        }
        out.triangles.push_back(m);
    }
    return out;
}

double stretchBound(const ResolvedSettings& s) {
    // kernelStretch (surface/AnisotropicKernel.cc): t = u / cbrt(u1 u2 u3), u in [1/kr, 1]: at most
    // kr^(2/3); with Yu & Turk's k_s scale k_s s1 u, s1 <= (2 l)^2 (the spread of points within l); kn for few neighbours.
    const double t = s.scale == KernelScale::YuTurkKs ? s.ks * 4.0 * s.neighbourRadius * s.neighbourRadius
                                                      : std::cbrt(s.kr * s.kr);
    return std::max({t, s.kn, 1.0});
}

// Stage A (TileStages.h). The memory guard of the tile gets what the process held as the tiles
// started (residentBytes, NaN: the frame's arrays with the model's base) and the merged field
// leave of the limit.
void fieldOfTile(const TileParticleSource& particles, const ResolvedSettings& settings, const Tile& t, const Tile& own,
                 const SplatLattice& lattice, const TileHalo& halo, StageTimer& timer,
                 openvdb::FloatGrid::Ptr& density, std::size_t& nearSurface, TileReport& report,
                 double residentBytes) {
    ResolvedSettings s = settings;  // its guard adds the model's base back: what the process holds counts once
    const double resident = std::isnan(residentBytes) ? modelResidentBytes(particles) : residentBytes;
    s.memoryLimitBytes -= resident - kBaseBytes + (density ? double(density->memUsage()) : 0.0);
    ParticleFrame sub;
    {
        auto scope = timer.scope("tile particles");
        sub = tileFrame(particles, t, s.voxelSize, halo.fieldWorld);
    }
    report.fieldParticles = sub.size();
    if (particles.readsFromFile()) report.readParticles += sub.size();
    for (const Vec3d& p : sub.position)
        report.ownParticles += own.contains({voxelOf(p[0], s.voxelSize), voxelOf(p[1], s.voxelSize), voxelOf(p[2], s.voxelSize)});
    SurfaceSize size;
    size.particles = sub.size();
    size.levelSet = s.buildLevelSet;
    checkSurfaceMemory(size, s.memoryLimitBytes);
    if (sub.empty()) return;
    const FieldSplats splats = buildFieldSplats(sub, s, timer, &lattice);
    for (const Splat& sp : splats.splats)
        if (!sp.constant && own.contains({voxelOf(sp.centre[0], s.voxelSize), voxelOf(sp.centre[1], s.voxelSize),
                                        voxelOf(sp.centre[2], s.voxelSize)}))
            ++nearSurface;
    openvdb::FloatGrid::Ptr field;
    {
        auto scope = timer.scope("rasterise");
        field = rasteriseField(splats, rasteriseOptions(s), &size);
    }
    report.rssMiB = currentMemoryMiB();
    report.estimatedBytes = estimateSurfaceBytes(size);
    report.fieldLeaves = field->tree().leafCount();
    auto scope = timer.scope("tile merge");
    if (!density) density = field->copyWithNewTree();
    copyBox(*field, *density, t.bbox(), true);
    for (auto it = field->tree().cbeginLeaf(); it; ++it) report.ownLeaves += own.bbox().isInside(it->origin());
}

// Stage B (TileStages.h).
void meshOfTile(const openvdb::FloatGrid& density, const ResolvedSettings& s, const Tile& t, int index,
                const Coord& origin, const TileHalo& halo, StageTimer& timer, MergedMesh& merged,
                openvdb::FloatGrid::Ptr& surface) {
    openvdb::FloatGrid::Ptr field = density.copyWithNewTree();
    copyBox(density, *field, t.bbox(halo.meshMarginVoxels), true);
    TriangleMesh mesh;
    {
        auto scope = timer.scope("mesh");
        mesh = meshIsoSurfaceInIndexSpace(*field, s.isoValue, s.adaptivity, origin);
    }
    if (mesh.triangles.empty()) return;
    const std::vector<Vec3f> unsmoothed = mesh.vertices;
    smoothMesh(mesh, s.meshSmoothing, timer);
    sharpenEdges(mesh, s.edgeSharpening, timer);
    if (s.buildLevelSet) {
        auto scope = timer.scope("level set");
        const TriangleMesh near = trianglesNear(mesh, unsmoothed, t, int(std::ceil(s.halfWidthVoxels)) + 5, origin);
        const openvdb::FloatGrid::Ptr ls = meshToSurfaceLevelSet(near, origin, *field, s.isoValue, s.halfWidthVoxels);
        if (!surface) surface = ls->copyWithNewTree();
        copyBox(*ls, *surface, t.bbox(), false);
    }
    auto scope = timer.scope("tile merge");
    addOwnedTriangles(mesh, unsmoothed, t, index, origin, merged);
}

// Stage C (TileStages.h).
void velocityOfTile(const TileParticleSource& particles, const ResolvedSettings& s, const Tile& t, int index,
                    const TileHalo& halo, const MergedMesh& merged, const openvdb::FloatGrid* surface,
                    StageTimer& timer, SurfaceResult& result, TileReport& report) {
    ParticleFrame sub;
    {
        auto scope = timer.scope("tile particles");
        sub = tileFrame(particles, t, s.voxelSize, halo.velocityWorld);
    }
    report.velocityParticles = sub.size();
    if (particles.readsFromFile()) report.readParticles += sub.size();
    std::vector<std::uint32_t> own;
    for (std::uint32_t v = 0; v < merged.vertexTile.size(); ++v)
        if (merged.vertexTile[v] == index) own.push_back(v);
    openvdb::FloatGrid::Ptr band;
    if (surface) {
        band = surface->copyWithNewTree();
        copyBox(*surface, *band, t.bbox(), false);
    }
    if (sub.empty() || (own.empty() && (!band || band->tree().leafCount() == 0))) return;
    auto scope = timer.scope("velocity");
    VelocitySampling sampling;
    sampling.kernelRadius = s.kernelRadius;
    sampling.voxelSize = s.voxelSize;
    std::vector<Vec3f> vertices;
    for (std::uint32_t v : own) vertices.push_back(result.mesh.vertices[v]);
    SurfaceVelocity vel = interpolateVelocities(sub, sampling, band.get(), vertices, result.mesh.origin);
    for (std::size_t i = 0; i < own.size(); ++i) result.mesh.velocities[own[i]] = vel.vertices[i];
    if (vel.band) {
        if (!result.grids->velocity) result.grids->velocity = vel.band->copyWithNewTree();
        copyBox(*vel.band, *result.grids->velocity, t.bbox(), false);
    }
}

void requireTileable(const ResolvedSettings& s) {
    if (s.method == SurfaceMethod::ZhuBridson)
        throw UsageError("tiles: zhu-bridson is not tiled (its level set is one sphere per particle): mesh the frame whole");
    if (s.voxelSize * s.voxelSize * s.voxelSize < kMinVoxelVolume)
        throw UsageError("tiles: voxel size " + std::to_string(s.voxelSize) +
                         " world units is below the smallest voxel OpenVDB accepts (1.44e-5): mesh the frame whole");
}

void flushToSpill(MergedMesh& merged, MeshSpill& spill) {
    spill.append(merged.mesh);
    merged.flushedVertices += merged.mesh.vertices.size();
    merged.mesh.vertices.clear();
    merged.mesh.normals.clear();
    merged.mesh.triangles.clear();
    merged.vertexTile.clear();  // only stage C's vertex velocities read it (not with a spill)
}

void pruneWeldIndex(MergedMesh& merged, const std::vector<Tile>& tiles, const TileCounts& counts, std::size_t done,
                    const Coord& origin) {
    // Per axis, the tiles' extents along it (tile (x, y, z) is x + nx (y + ny z), makeTiles).
    std::array<std::vector<std::int64_t>, 3> lo;
    for (int a = 0, stride = 1; a < 3; stride *= counts.n[a], ++a)
        for (int k = 0; k < counts.n[a]; ++k) lo[a].push_back(tiles[std::size_t(k * stride)].lo[a]);
    for (auto it = merged.index.begin(); it != merged.index.end();) {
        Vec3f v;
        std::memcpy(v.data(), it->first.b, sizeof it->first.b);
        const std::array<std::int64_t, 3> c = cellOf(v, origin);
        // The last tile whose box grown by the reach holds the vertex's cell, per axis, then overall.
        std::array<std::size_t, 3> last{};
        for (int a = 0; a < 3; ++a)
            last[a] = std::size_t(std::upper_bound(lo[a].begin() + 1, lo[a].end(), c[a] + kWeldReachVoxels) - lo[a].begin()) - 1;
        const std::size_t latest = last[0] + std::size_t(counts.n[0]) * (last[1] + std::size_t(counts.n[1]) * last[2]);
        it = latest > done ? std::next(it) : merged.index.erase(it);
    }
}

void finishSpill(MeshSpill& spill, const openvdb::math::Transform& transform, const Coord& origin) {
    const Eigen::Vector3d shift = meshWorldShift(spill.lowest(), spill.highest(), transform, origin);
    const openvdb::math::Transform::Ptr t = transform.copy();
    spill.finish(shift, [t, origin, shift](Eigen::Vector3f* v, std::size_t n) { indexVerticesToWorld(v, n, *t, origin, shift); });
}

SplatLattice frameLattice(const TileParticleSource& particles, const ResolvedSettings& s) {
    try {
        return fieldSplatLattice(boundingCorners(particles), s);
    } catch (const std::invalid_argument& e) {
        throw InputError(e.what());
    }
}

}  // namespace tiles

using namespace tiles;

TileHalo tileHalo(const ResolvedSettings& s) {
    TileHalo h;
    const double v = s.voxelSize;
    if (s.method == SurfaceMethod::Isotropic)
        h.fieldWorld = s.kernelRadius + 2 * v;  // kernels of radius h at the particles, no statistics
    else
        h.fieldWorld = std::fabs(s.lambda) * s.neighbourRadius + s.kernelRadius * stretchBound(s) +
                       std::max(s.neighbourRadius, s.kernelRadius) + 2 * v;
    VelocitySampling sampling;
    sampling.kernelRadius = s.kernelRadius;
    sampling.voxelSize = v;
    h.velocityWorld = s.kernelRadius + 2 * std::sqrt(3.0) * velocityNodeSpacing(sampling) * v + 4 * v;
    const MeshSmoothingSettings& m = s.meshSmoothing;
    // Pre-smoothing passes, its normals, the weights (a neighbour's normal), 2n passes, the final
    // normals, and whether a vertex is fixed (its fan): one ring each.
    h.smoothingRings = m.iterations > 0 ? m.featurePreSmoothing + 2 * m.iterations + 4 : 2;
    // Edge sharpening: the feature test (a ring), the zone's rings, and per step the ring's normals.
    const EdgeSharpeningSettings& e = s.edgeSharpening;
    if (e.iterations > 0) h.smoothingRings += 1 + e.featureRings + 2 * e.iterations;
    // The level set of a voxel reads triangles within halfWidth + 1 voxels (seeds, then shells),
    // whose vertices lie within 2 more; then 2 cells of slack, rounded up to whole leaves.
    const int margin = h.smoothingRings + int(std::ceil(s.halfWidthVoxels)) + 5;
    h.meshMarginVoxels = (margin + kLeafDim - 1) / kLeafDim * kLeafDim;
    return h;
}

namespace {

/// All the particles of `particles`, for a frame done whole.
ParticleFrame wholeFrame(const TileParticleSource& particles) {
    return particles.particlesNear([](const Vec3d&) { return true; });
}

/// reconstructSurfaceWithinMemory with `whole` doing the frame whole.
SurfaceResult withinMemory(const TileParticleSource& particles, const std::function<SurfaceResult()>& whole,
                           const ResolvedSettings& s, StageTimer& timer, std::vector<TileReport>& reports,
                           int maxTilesPerAxis, const InterruptQuery* interrupt, MeshSpill* spill, double residentBytes) {
    reports.clear();
    const double resident = std::isnan(residentBytes) ? residentBytesNow(particles) : residentBytes;
    // What cannot be tiled (reconstructSurfaceTiled's UsageErrors) keeps the frame's error.
    const bool tileable = s.method != SurfaceMethod::ZhuBridson && s.voxelSize * s.voxelSize * s.voxelSize >= kMinVoxelVolume &&
                          maxTilesPerAxis >= 2;
    // Before stage 1: a frame too big whole goes to tiles without running its statistics whole.
    int k = tileable && std::isfinite(s.memoryLimitBytes) ? chooseTilesBeforeStatistics(particles, s, maxTilesPerAxis, resident).perAxis
                                                          : 1;
    if (k == 1) {
        try {
            return whole();
        } catch (const MemoryLimitError&) {  // a later guard (the rasteriser's counts, the voxel cap)
            if (!tileable) throw;
            k = 2;
        }
    }
    for (;;) {
        try {
            TileCounts counts;
            counts.n = {k, k, k};
            return reconstructSurfaceTiled(particles, s, counts, timer, &reports, interrupt, spill, residentBytes);
        } catch (const MeshPhaseOverMemory& e) {  // its k is computed from the colour field, the same for every tiling
            if (e.tilesPerAxis <= k || e.tilesPerAxis > maxTilesPerAxis) throw MemoryLimitError(e.what());
            k = e.tilesPerAxis;
        } catch (const MemoryLimitError&) {
            if (k >= maxTilesPerAxis) throw;
            ++k;
        }
    }
}

}  // namespace

SurfaceResult reconstructSurfaceTiled(const ParticleFrame& frame, const ResolvedSettings& s, const TileCounts& counts,
                                      StageTimer& timer, std::vector<TileReport>* reports,
                                      const InterruptQuery* interrupt, MeshSpill* spill, double residentBytes) {
    requireTileable(s);
    if (frame.empty() || counts.total() == 1) return reconstructSurface(frame, s, timer, interrupt);
    return reconstructSurfaceTiled(FrameParticles(frame), s, counts, timer, reports, interrupt, spill, residentBytes);
}

SurfaceResult reconstructSurfaceTiled(const TileParticleSource& particles, const ResolvedSettings& s, const TileCounts& counts,
                                      StageTimer& timer, std::vector<TileReport>* reports,
                                      const InterruptQuery* interrupt, MeshSpill* spill, double residentBytes) {
    requireTileable(s);
    if (particles.empty() || counts.total() == 1) return reconstructSurface(wholeFrame(particles), s, timer, interrupt);
    const bool measured = std::isnan(residentBytes);
    const double startBytes = measured ? residentBytesNow(particles) : residentBytes;
    openvdb::initialize();
    const std::vector<Tile> tiles = makeTiles(particles, s.voxelSize, counts);
    const TileHalo halo = tileHalo(s);
    const SplatLattice lattice = frameLattice(particles, s);
    std::vector<TileReport> rep(tiles.size());
    using Clock = std::chrono::steady_clock;
    SurfaceResult result;
    result.particles = particles.size();
    result.grids = std::make_shared<SurfaceGrids>();

    // A. The colour field, tile by tile.
    for (std::size_t i = 0; i < tiles.size(); ++i) {
        throwIfInterrupted(interrupt, "tile");
        const auto start = Clock::now();
        ResidentPeak peak;
        rep[i].index = int(i);
        for (int a = 0; a < 3; ++a) rep[i].box[2 * a] = tiles[i].lo[a], rep[i].box[2 * a + 1] = tiles[i].hi[a];
        fieldOfTile(particles, s, tiles[i], tiles[i], lattice, halo, timer, result.grids->density, result.nearSurfaceParticles, rep[i],
                    startBytes);
        rep[i].seconds += std::chrono::duration<double>(Clock::now() - start).count();
        rep[i].peakMiB = std::max(rep[i].peakMiB, peak.stopMiB());
        if (rep[i].estimatedBytes > result.estimatedBytes) {
            result.estimatedBytes = rep[i].estimatedBytes;
            result.size.particles = rep[i].fieldParticles;
        }
    }
    if (s.method == SurfaceMethod::Isotropic) result.nearSurfaceParticles = particles.size();
    result.size.levelSet = s.buildLevelSet;
    if (!result.grids->density) return reconstructSurface(ParticleFrame(), s, timer);
    const openvdb::FloatGrid& density = *result.grids->density;
    result.activeVoxels = density.activeVoxelCount();
    result.leafNodes = density.tree().leafCount();
    if (std::isfinite(s.memoryLimitBytes)) {  // the mesh phase, from what stage A left resident
        if (measured) returnFreedMemory();
        const double mib = measured ? currentMemoryMiB() : 0.0;
        const double resident = mib > 0 ? mib * 1048576.0 : startBytes + double(density.memUsage());
        requireMeshPhaseWithinMemory(particles, density, s, counts, resident, kMaxTilesPerAxis);
    }

    // B. Mesh, smoothing and level set, tile by tile, relative to the untiled origin.
    const Coord origin = particleMeshOrigin(boundingCorners(particles), s.voxelSize);
    MergedMesh merged;
    for (std::size_t i = 0; i < tiles.size(); ++i) {
        throwIfInterrupted(interrupt, "tile");
        const auto start = Clock::now();
        ResidentPeak peak;
        meshOfTile(density, s, tiles[i], int(i), origin, halo, timer, merged, result.grids->surface);
        if (spill) {
            flushToSpill(merged, *spill);
            pruneWeldIndex(merged, tiles, counts, i, origin);
        }
        rep[i].seconds += std::chrono::duration<double>(Clock::now() - start).count();
        rep[i].peakMiB = std::max(rep[i].peakMiB, peak.stopMiB());
    }
    if (s.buildLevelSet) {
        auto scope = timer.scope("level set");
        if (!result.grids->surface)  // no surface: the empty level set of an empty mesh
            result.grids->surface = meshToSurfaceLevelSet(TriangleMesh(), origin, density, s.isoValue, s.halfWidthVoxels);
        openvdb::tools::signedFloodFill(result.grids->surface->tree());
        openvdb::tools::pruneLevelSet(result.grids->surface->tree());
    }
    if (spill) {  // the mesh stays on disk: no vertex velocities (what the spill's .obj does not hold)
        finishSpill(*spill, density.transform(), origin);
        result.mesh.origin = spill->origin();
        merged = MergedMesh();  // frees the weld index
    } else {
        result.mesh = std::move(merged.mesh);
        auto scope = timer.scope("mesh");
        indexMeshToWorld(result.mesh, density.transform(), origin);
    }

    // C. Velocities, tile by tile.
    if (s.buildVelocities && particles.hasVelocity()) {
        result.mesh.velocities.assign(result.mesh.vertices.size(), Vec3f::Zero());
        for (std::size_t i = 0; i < tiles.size(); ++i) {
            throwIfInterrupted(interrupt, "tile");
            const auto start = Clock::now();
            ResidentPeak peak;
            velocityOfTile(particles, s, tiles[i], int(i), halo, merged, result.grids->surface.get(), timer, result, rep[i]);
            rep[i].seconds += std::chrono::duration<double>(Clock::now() - start).count();
            rep[i].peakMiB = std::max(rep[i].peakMiB, peak.stopMiB());
        }
    }
    if (reports) *reports = std::move(rep);
    return result;
}

SurfaceResult reconstructSurfaceWithinMemory(const ParticleFrame& frame, const ResolvedSettings& s, StageTimer& timer,
                                             std::vector<TileReport>& reports, int maxTilesPerAxis,
                                             const InterruptQuery* interrupt, MeshSpill* spill, double residentBytes,
                                             const MeshConsumer& meshReady) {
    return withinMemory(
        FrameParticles(frame), [&] { return reconstructSurface(frame, s, timer, interrupt, meshReady); }, s, timer, reports,
        maxTilesPerAxis, interrupt, spill, residentBytes);
}

SurfaceResult reconstructSurfaceWithinMemory(const TileParticleSource& particles, const ResolvedSettings& s, StageTimer& timer,
                                             std::vector<TileReport>& reports, int maxTilesPerAxis,
                                             const InterruptQuery* interrupt, MeshSpill* spill, double residentBytes,
                                             const MeshConsumer& meshReady) {
    const auto whole = [&] { return reconstructSurface(wholeFrame(particles), s, timer, interrupt, meshReady); };
    return withinMemory(particles, whole, s, timer, reports, maxTilesPerAxis, interrupt, spill, residentBytes);
}

}  // namespace aniso
