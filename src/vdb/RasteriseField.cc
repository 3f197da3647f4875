#include "vdb/RasteriseField.h"

#include "core/Errors.h"
#include "surface/CubicSpline.h"
#include "vdb/SurfaceGrids.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace aniso {

openvdb::math::Transform::Ptr surfaceTransform(double voxelSize) {
    return openvdb::math::Transform::createLinearTransform(voxelSize);
}

namespace _internal {

using LeafT = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafDim = int(LeafT::DIM);  // 8
constexpr int kLeafLog2 = int(LeafT::LOG2DIM);
constexpr int kKeyBits = 21;
constexpr std::int64_t kKeyMax = (std::int64_t(1) << kKeyBits) - 1;
// VDB index coordinates are 32-bit; keep a margin for the narrow band and the mesher.
constexpr double kIndexLimit = double(std::numeric_limits<std::int32_t>::max()) - 4096.0;

/// Voxel-index bounding box of a splat (inclusive).
struct IndexBox {
    std::int64_t lo[3], hi[3];
};

IndexBox splatBox(const Splat& s, double invVoxel) {
    IndexBox b;
    for (int a = 0; a < 3; ++a) {
        const double c = s.centre[a] * invVoxel, e = double(s.halfExtent[a]) * invVoxel;
        if (!(std::fabs(c) + e < kIndexLimit))
            throw UsageError("particle at " + std::to_string(s.centre[a]) + " (axis " + std::to_string(a) +
                             ") is beyond the 32-bit VDB index range at voxel size " +
                             std::to_string(1.0 / invVoxel) + ": |position| / voxel must stay below 2^31");
        b.lo[a] = std::int64_t(std::ceil(c - e));
        b.hi[a] = std::int64_t(std::floor(c + e));
    }
    return b;
}

std::int64_t leafOf(std::int64_t v) { return v >> kLeafLog2; }  // arithmetic shift = floor(v / 8)

/// floor and ceil of t in [-64, 64] by truncation of a positive number (std::floor and std::ceil
/// are several instructions each without SSE4.1, and they sit in the rasteriser's row setup).
inline int floorSmall(float t) { return int(t + 65.0f) - 65; }
inline int ceilSmall(float t) { return 65 - int(65.0f - t); }

/// P(sqrt(u)) for u = q^2 in [0, 1], tabulated at 2048 intervals with linear interpolation:
/// no square root per voxel. Largest error 2e-5 (near u = 0, where P is least smooth in u).
class SplineTable {
public:
    static constexpr int kSize = 2048;
    SplineTable() {
        for (int i = 0; i <= kSize; ++i) mValue[i] = splineShape(std::sqrt(double(i) / kSize));
        mValue[kSize + 1] = 0.0f;
    }
    float operator()(float u) const {  // u in [0, 1)
        const float x = u * float(kSize);
        const int i = int(x);
        return mValue[i] + (x - float(i)) * (mValue[i + 1] - mValue[i]);
    }
private:
    float mValue[kSize + 2];
};

const SplineTable& splineTable() {
    static const SplineTable table;
    return table;
}

/// Adds one splat to a leaf buffer (offset = 64 x + 8 y + z, the LeafNode layout).
void addSplat(const Splat& s, const IndexBox& box, const openvdb::Coord& origin, double voxel, float* buf) {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = int(std::max<std::int64_t>(box.lo[a], origin[a]) - origin[a]);
        hi[a] = int(std::min<std::int64_t>(box.hi[a], origin[a] + kLeafDim - 1) - origin[a]);
        if (lo[a] > hi[a]) return;
    }
    // r(x, y, z) = G (p(x, y, z) - centre) = r0 + x gx + y gy + z gz, in float relative to the
    // centre (computed in double first: exact for scenes far from the origin).
    Eigen::Vector3d d0;
    for (int a = 0; a < 3; ++a) d0[a] = double(origin[a] + lo[a]) * voxel - s.centre[a];
    const Eigen::Vector3f r0 = s.g * d0.cast<float>();
    const Eigen::Vector3f gx = s.g.col(0) * float(voxel), gy = s.g.col(1) * float(voxel),
                          gz = s.g.col(2) * float(voxel);
    const float amp = s.amplitude;
    const float gzz = gz.squaredNorm();  // > 0: G is invertible
    const float invGzz = 1.0f / gzz;
    const SplineTable& table = splineTable();
    // For a slice x, the ellipsoid's y-range: minimise |u + Y gy + Z gz|^2 over Z (Schur
    // complement), a quadratic a Y^2 + 2 b Y + c < 0 in Y = y - lo[1].
    const float gyz = gy.dot(gz), ay = gy.squaredNorm() - gyz * gyz * invGzz;
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const Eigen::Vector3f rx = r0 + float(x - lo[0]) * gx;
        int ylo = lo[1], yhi = hi[1];
        if (ay > 0.0f) {
            const float uz = rx.dot(gz);
            const float by = rx.dot(gy) - uz * gyz * invGzz, cy = rx.squaredNorm() - uz * uz * invGzz - 1.0f;
            const float dy = by * by - ay * cy;
            if (dy <= 0.0f) continue;
            const float ry = std::sqrt(dy);
            ylo = std::max(lo[1], lo[1] + ceilSmall(std::clamp((-by - ry) / ay, -64.0f, 64.0f)) - 1);
            yhi = std::min(hi[1], lo[1] + floorSmall(std::clamp((-by + ry) / ay, -64.0f, 64.0f)) + 1);
        }
        for (int y = ylo; y <= yhi; ++y) {
            const Eigen::Vector3f rxy = rx + float(y - lo[1]) * gy;
            // |rxy + t gz|^2 < 1 on an interval of t = z - lo[2]: only those voxels are visited.
            const float b = rxy.dot(gz), c = rxy.squaredNorm() - 1.0f;
            const float disc = b * b - gzz * c;
            if (disc <= 0.0f) continue;
            const float root = std::sqrt(disc);
            const float t0 = std::clamp((-b - root) * invGzz, -64.0f, 64.0f);  // clamped: a leaf is 8 wide
            const float t1 = std::clamp((-b + root) * invGzz, -64.0f, 64.0f);
            const int z0 = std::max(lo[2], lo[2] + ceilSmall(t0));
            const int z1 = std::min(hi[2], lo[2] + floorSmall(t1));
            if (z0 > z1) continue;
            // q^2 along the row by second differences: q2(z + 1) = q2(z) + dq, dq += 2 |gz|^2.
            const Eigen::Vector3f r = rxy + float(z0 - lo[2]) * gz;
            float q2 = r.squaredNorm(), dq = 2.0f * r.dot(gz) + gzz;
            float* row = buf + (x << 6) + (y << 3);
            if (s.constant) {
                for (int z = z0; z <= z1; ++z, q2 += dq, dq += 2.0f * gzz)
                    if (q2 < 1.0f) row[z] += amp;
            } else {
                for (int z = z0; z <= z1; ++z, q2 += dq, dq += 2.0f * gzz)
                    if (q2 < 1.0f) row[z] += amp * table(q2);
            }
        }
    }
}

/// The tile value of a deep-interior leaf, or 0 when the leaf must be evaluated voxel by voxel:
/// some splat is a kernel (near the surface), or the field of the constant splats at the
/// leaf's centre or at one of its 8 corner voxels is not above options.interiorTileAbove.
float deepInteriorValue(const FieldSplats& fs, const std::vector<std::pair<std::uint64_t, std::uint32_t>>& pairs,
                        std::size_t begin, std::size_t end, const openvdb::Coord& origin, const RasteriseOptions& o) {
    for (std::size_t p = begin; p < end; ++p)
        if (!fs.splats[pairs[p].second].constant) return 0.0f;
    const double v = o.voxelSize;
    const double h = kLeafDim - 1;
    const double probes[9][3] = {{h / 2, h / 2, h / 2}, {0, 0, 0}, {h, 0, 0}, {0, h, 0}, {0, 0, h},
                                 {h, h, 0},             {h, 0, h}, {0, h, h}, {h, h, h}};
    float centre = 0.0f;
    for (int k = 0; k < 9; ++k) {
        const Vec3d x((origin.x() + probes[k][0]) * v, (origin.y() + probes[k][1]) * v, (origin.z() + probes[k][2]) * v);
        double sum = 0;
        for (std::size_t p = begin; p < end; ++p) {
            const Splat& s = fs.splats[pairs[p].second];
            if ((s.g.cast<double>() * (x - s.centre)).squaredNorm() < 1.0) sum += s.amplitude;
        }
        if (!(sum > o.interiorTileAbove)) return 0.0f;
        if (k == 0) centre = float(sum);
    }
    return centre;
}

}  // namespace _internal

openvdb::FloatGrid::Ptr rasteriseField(const FieldSplats& fs, const RasteriseOptions& o) {
    using namespace _internal;
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
    grid->setTransform(surfaceTransform(o.voxelSize));
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->setName("density");
    const std::size_t n = fs.splats.size();
    if (n == 0) return grid;
    const double invVoxel = 1.0 / o.voxelSize;

    // 1. Index boxes and the leaf range (keys are leaf coordinates relative to the lowest leaf).
    std::vector<IndexBox> boxes(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) boxes[i] = splatBox(fs.splats[i], invVoxel);
    });
    std::int64_t leafLo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, leafHi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
    double visits = 0;  // (leaf, splat) pairs
    for (const IndexBox& b : boxes) {
        double count = 1;
        for (int a = 0; a < 3; ++a) {
            leafLo[a] = std::min(leafLo[a], leafOf(b.lo[a]));
            leafHi[a] = std::max(leafHi[a], leafOf(b.hi[a]));
            count *= double(leafOf(b.hi[a]) - leafOf(b.lo[a]) + 1);
        }
        visits += count;
    }
    // About 64 splats touch a leaf where kernels overlap most: the pairs follow --max-voxels, at
    // most 4e8 (6.4 GB) whatever it says.
    const double maxVisits = std::min(4.0e8, std::max(1.0e6, 64.0 * o.maxVoxels / 512.0));
    if (visits > maxVisits)
        throw UsageError("voxel size " + std::to_string(o.voxelSize) + " is too small for these particles: " +
                         std::to_string(visits) + " leaf visits (limit " + std::to_string(maxVisits) +
                         "); use a larger --voxel-size");
    for (int a = 0; a < 3; ++a)
        if (leafHi[a] - leafLo[a] > kKeyMax)
            throw UsageError("the fluid spans more than " + std::to_string(kKeyMax * kLeafDim) +
                             " voxels along an axis at voxel size " + std::to_string(o.voxelSize) +
                             "; use a larger --voxel-size");
    auto keyOf = [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
        return (std::uint64_t(lx - leafLo[0]) << (2 * kKeyBits)) | (std::uint64_t(ly - leafLo[1]) << kKeyBits) |
               std::uint64_t(lz - leafLo[2]);
    };

    // 2. (leaf key, splat) pairs: count, prefix sum, fill, sort (a total order: deterministic).
    std::vector<std::uint64_t> offsets(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const IndexBox& b = boxes[i];
        std::uint64_t c = 1;
        for (int a = 0; a < 3; ++a) c *= std::uint64_t(leafOf(b.hi[a]) - leafOf(b.lo[a]) + 1);
        offsets[i + 1] = offsets[i] + c;
    }
    std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs(offsets[n]);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
            const IndexBox& b = boxes[i];
            std::uint64_t w = offsets[i];
            for (std::int64_t lx = leafOf(b.lo[0]); lx <= leafOf(b.hi[0]); ++lx)
                for (std::int64_t ly = leafOf(b.lo[1]); ly <= leafOf(b.hi[1]); ++ly)
                    for (std::int64_t lz = leafOf(b.lo[2]); lz <= leafOf(b.hi[2]); ++lz)
                        pairs[w++] = {keyOf(lx, ly, lz), std::uint32_t(i)};
        }
    });
    tbb::parallel_sort(pairs.begin(), pairs.end());

    // 3. Unique leaves and the memory guard.
    std::vector<std::size_t> leafStart;
    for (std::size_t p = 0; p < pairs.size(); ++p)
        if (p == 0 || pairs[p].first != pairs[p - 1].first) leafStart.push_back(p);
    const std::size_t leafCount = leafStart.size();
    leafStart.push_back(pairs.size());
    if (double(leafCount) * 512.0 > o.maxVoxels)
        throw UsageError("the colour field would allocate " + std::to_string(leafCount * 512) + " voxels (limit " +
                         std::to_string(o.maxVoxels) + ", --max-voxels); use a larger --voxel-size");

    // 4. Gather per leaf, in parallel; each leaf sums its splats in index order.
    std::vector<LeafT*> leaves(leafCount, nullptr);
    std::vector<float> tiles(leafCount, 0.0f);  // > 0: the leaf is a deep-interior tile
    const std::uint64_t mask = (std::uint64_t(1) << kKeyBits) - 1;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount, 4), [&](const tbb::blocked_range<std::size_t>& r) {
        float buf[LeafT::SIZE];
        for (std::size_t L = r.begin(); L < r.end(); ++L) {
            const std::uint64_t key = pairs[leafStart[L]].first;
            const openvdb::Coord origin(int((std::int64_t(key >> (2 * kKeyBits)) + leafLo[0]) * kLeafDim),
                                        int((std::int64_t((key >> kKeyBits) & mask) + leafLo[1]) * kLeafDim),
                                        int((std::int64_t(key & mask) + leafLo[2]) * kLeafDim));
            if (std::isfinite(o.interiorTileAbove)) {
                const float tile = deepInteriorValue(fs, pairs, leafStart[L], leafStart[L + 1], origin, o);
                if (tile > 0.0f) { tiles[L] = tile; continue; }
            }
            std::fill(buf, buf + LeafT::SIZE, 0.0f);
            for (std::size_t p = leafStart[L]; p < leafStart[L + 1]; ++p) {
                const std::uint32_t i = pairs[p].second;
                addSplat(fs.splats[i], boxes[i], origin, o.voxelSize, buf);
            }
            bool any = false;
            for (float v : buf) any = any || v > 0.0f;
            if (!any) continue;
            auto* leaf = new LeafT(origin, 0.0f, false);
            for (openvdb::Index k = 0; k < LeafT::SIZE; ++k)
                if (buf[k] > 0.0f) leaf->setValueOn(k, buf[k]);
            leaves[L] = leaf;
        }
    });

    // 5. Insert the leaves in key order (serial: the tree is not thread-safe to grow).
    auto& tree = grid->tree();
    for (std::size_t L = 0; L < leafCount; ++L) {
        if (leaves[L]) tree.addLeaf(leaves[L]);
        else if (tiles[L] > 0.0f) {
            const std::uint64_t key = pairs[leafStart[L]].first;
            const openvdb::Coord origin(int((std::int64_t(key >> (2 * kKeyBits)) + leafLo[0]) * kLeafDim),
                                        int((std::int64_t((key >> kKeyBits) & mask) + leafLo[1]) * kLeafDim),
                                        int((std::int64_t(key & mask) + leafLo[2]) * kLeafDim));
            tree.addTile(1, origin, tiles[L], true);  // level 1: one leaf's 8^3 voxels
        }
    }
    return grid;
}

}  // namespace aniso
