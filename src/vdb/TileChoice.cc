#include "vdb/TileChoice.h"

#include "core/MemoryBudget.h"
#include "core/ResourceUsage.h"
#include "vdb/TileStages.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace aniso {

namespace {

using namespace tiles;

/// The leaves a box of half width `halfVoxels` around index-space point c touches, as the
/// rasteriser counts a splat's (vdb/LeafBins.cc: splatBox, leavesOf).
double leavesOfCube(const Vec3d& c, double halfVoxels) {
    double count = 1;
    for (int a = 0; a < 3; ++a) {
        const std::int64_t lo = std::int64_t(std::ceil(c[a] - halfVoxels)), hi = std::int64_t(std::floor(c[a] + halfVoxels));
        count *= double((hi >> 3) - (lo >> 3) + 1);
    }
    return count;
}

struct Counts {
    std::vector<std::size_t> particles;
    std::vector<double> visits;  // whole numbers: sums exact to 2^53, the same in any order
    explicit Counts(std::size_t n = 0) : particles(n, 0), visits(n, 0.0) {}
};

}  // namespace

std::vector<SurfaceSize> tileSizesBeforeStatistics(const ParticleFrame& frame, const ResolvedSettings& s,
                                                   const TileCounts& counts) {
    return tileSizesBeforeStatistics(FrameParticles(frame), s, counts);
}

std::vector<SurfaceSize> tileSizesBeforeStatistics(const TileParticleSource& particles, const ResolvedSettings& s,
                                                   const TileCounts& counts) {
    const std::vector<Tile> tiles = counts.total() == 1 ? std::vector<Tile>{wholeSpace()}
                                                        : makeTiles(particles, s.voxelSize, counts);
    const double halo = tileHalo(s).fieldWorld, invVoxel = 1.0 / s.voxelSize, half = double(float(s.kernelRadius)) * invVoxel;  // as the splat's float half extent
    const int stride[3] = {1, counts.n[0], counts.n[0] * counts.n[1]};
    Counts sums(tiles.size());
    particles.forEachPositionRun([&](const Vec3d* positions, std::size_t n) {
        const Counts run = tbb::parallel_reduce(
            tbb::blocked_range<std::size_t>(0, n, 1 << 14), Counts(tiles.size()),
            [&](const tbb::blocked_range<std::size_t>& r, Counts c) {
                for (std::size_t i = r.begin(); i < r.end(); ++i) {
                    const Vec3d& p = positions[i];
                    int first[3], last[3];
                    for (int a = 0; a < 3; ++a) {  // the run of tiles along axis a near p
                        first[a] = counts.n[a], last[a] = -1;
                        for (int k = 0; k < counts.n[a]; ++k)
                            if (tiles[std::size_t(k * stride[a])].nearOnAxis(a, p[a], s.voxelSize, halo))
                                first[a] = std::min(first[a], k), last[a] = k;
                    }
                    const double leaves = leavesOfCube(p * invVoxel, half);
                    for (int z = first[2]; z <= last[2]; ++z)
                        for (int y = first[1]; y <= last[1]; ++y)
                            for (int x = first[0]; x <= last[0]; ++x) {
                                const std::size_t t = std::size_t(x * stride[0] + y * stride[1] + z * stride[2]);
                                ++c.particles[t];
                                c.visits[t] += leaves;
                            }
                }
                return c;
            },
            [](Counts a, const Counts& b) {
                for (std::size_t t = 0; t < a.particles.size(); ++t) a.particles[t] += b.particles[t], a.visits[t] += b.visits[t];
                return a;
            });
        for (std::size_t t = 0; t < tiles.size(); ++t) sums.particles[t] += run.particles[t], sums.visits[t] += run.visits[t];
    });
    std::vector<SurfaceSize> sizes(tiles.size());
    for (std::size_t t = 0; t < tiles.size(); ++t) {
        sizes[t].particles = sums.particles[t];
        sizes[t].leafVisits = sums.visits[t];
        sizes[t].levelSet = s.buildLevelSet;
    }
    return sizes;
}

double modelResidentBytes(const ParticleFrame& frame) { return modelResidentBytes(FrameParticles(frame)); }

double modelResidentBytes(const TileParticleSource& particles) { return kBaseBytes + particles.residentBytes(); }

double residentBytesNow(const ParticleFrame& frame) { return residentBytesNow(FrameParticles(frame)); }

double residentBytesNow(const TileParticleSource& particles) {
    const double mib = currentMemoryMiB();
    return mib > 0 ? mib * 1048576.0 : modelResidentBytes(particles);
}

double tileFieldWorkBytes(const SurfaceSize& size) { return estimateSurfaceBytes(size) - kBaseBytes; }

double meshPhaseBytes(const TileParticleSource& particles, const openvdb::FloatGrid& density, const ResolvedSettings& s,
                      const TileCounts& counts, double residentBytes) {
    const std::vector<Tile> tiles = makeTiles(particles, s.voxelSize, counts);
    const int margin = tileHalo(s).meshMarginVoxels;
    std::vector<CoordBBox> boxes;
    for (const Tile& t : tiles) boxes.push_back(t.bbox(margin));
    std::vector<double> leaves(tiles.size(), 0.0);
    for (auto it = density.tree().cbeginLeaf(); it; ++it)
        for (std::size_t t = 0; t < boxes.size(); ++t) leaves[t] += boxes[t].isInside(it->origin());
    const double work = kMeshPhaseBytesPerVoxel * 512.0 * *std::max_element(leaves.begin(), leaves.end());
    const bool velocities = s.buildLevelSet && s.buildVelocities && particles.hasVelocity();
    const double merged = double(density.memUsage()) * (kMergedPerColourField + (velocities ? kMergedPerColourFieldVelocity : 0.0));
    return residentBytes + merged + work + (s.buildLevelSet ? kVdbWriteBufferBytes : 0.0);
}

void requireMeshPhaseWithinMemory(const TileParticleSource& particles, const openvdb::FloatGrid& density, const ResolvedSettings& s,
                                  const TileCounts& counts, double residentBytes, int maxTilesPerAxis) {
    const double need = meshPhaseBytes(particles, density, s, counts, residentBytes);
    if (!(need > s.memoryLimitBytes)) return;
    int fits = 0;
    for (int k = std::max({counts.n[0], counts.n[1], counts.n[2]}) + 1; k <= maxTilesPerAxis && fits == 0; ++k) {
        TileCounts next;
        next.n = {k, k, k};
        if (!(meshPhaseBytes(particles, density, s, next, residentBytes) > s.memoryLimitBytes)) fits = k;
    }
    char text[320];
    std::snprintf(text, sizeof text,
                  "the frame's mesh phase as %dx%dx%d tiles needs an estimated %s (the %s resident after the colour "
                  "field, plus its largest tile's mesh work and the merged grids), more than the memory limit of %s%s",
                  counts.n[0], counts.n[1], counts.n[2], formatGiB(need).c_str(), formatGiB(residentBytes).c_str(),
                  formatGiB(s.memoryLimitBytes).c_str(), fits ? "" : " for every tiling tried");
    throw MeshPhaseOverMemory(text, fits);
}

namespace {

/// The model's bytes for a frame of `particles` particles done whole with every splat at its most leaves.
double wholeFrameBoundBytes(std::size_t particles, const ResolvedSettings& s) {
    const double halfVoxels = double(float(s.kernelRadius)) / s.voxelSize;
    const double leavesPerAxis = std::floor(2.0 * halfVoxels / 8.0) + 2.0;
    SurfaceSize bound;
    bound.particles = particles;
    bound.leafVisits = double(particles) * leavesPerAxis * leavesPerAxis * leavesPerAxis;
    bound.levelSet = s.buildLevelSet;
    return estimateSurfaceBytes(bound);
}

}  // namespace

bool mayExceedMemoryWhole(std::size_t particles, const ResolvedSettings& s) {
    return particles > 0 && wholeFrameBoundBytes(particles, s) > s.memoryLimitBytes;
}

TileChoice chooseTilesBeforeStatistics(const ParticleFrame& frame, const ResolvedSettings& s, int maxTilesPerAxis,
                                       double residentBytes) {
    return chooseTilesBeforeStatistics(FrameParticles(frame), s, maxTilesPerAxis, residentBytes);
}

TileChoice chooseTilesBeforeStatistics(const TileParticleSource& particles, const ResolvedSettings& s, int maxTilesPerAxis,
                                       double residentBytes) {
    TileChoice choice;
    if (std::isnan(residentBytes)) residentBytes = modelResidentBytes(particles);
    if (particles.empty()) return choice;
    // Most frames fit whole by far: bound the pass's count from above (every splat at its
    // most leaves) and skip the pass when even that fits.
    choice.estimatedBytes = wholeFrameBoundBytes(particles.size(), s);
    if (!(choice.estimatedBytes > s.memoryLimitBytes)) return choice;
    SurfaceSize largest;
    for (int k = 1; k <= std::max(1, maxTilesPerAxis); ++k) {
        TileCounts counts;
        counts.n = {k, k, k};
        const std::vector<SurfaceSize> sizes = tileSizesBeforeStatistics(particles, s, counts);
        choice.perAxis = k;
        choice.estimatedBytes = 0;
        for (const SurfaceSize& size : sizes) {
            // k > 1: what the process holds, and the larger of the tile's field work, the .vdb
            // write's buffers (a floor of the mesh phase, which comes with the merged field too)
            // and the source's read buffers (a tile read from a file).
            const double need = k > 1 ? residentBytes + std::max({tileFieldWorkBytes(size),
                                                                  s.buildLevelSet ? kVdbWriteBufferBytes : 0.0,
                                                                  particles.readBufferBytes()})
                                      : estimateSurfaceBytes(size);
            if (need > choice.estimatedBytes) choice.estimatedBytes = need, largest = size;
        }
        if (!(choice.estimatedBytes > s.memoryLimitBytes)) return choice;
    }
    char detail[200];
    std::snprintf(detail, sizeof detail, "the largest of %d^3 tiles: %zu particles, %.3g leaf visits, and what the process holds",
                  choice.perAxis, largest.particles, largest.leafVisits);
    requireMemory(choice.estimatedBytes, s.memoryLimitBytes, "the frame", detail);
    return choice;
}

}  // namespace aniso
