#include "vdb/RasteriseField.h"

#include "core/Errors.h"
#include "vdb/SurfaceGrids.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

/// "0.0125", "2.63e+11": a count or a length for a message (3 significant digits, no "%f" tail).
std::string formatCount(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", value);
    return text;
}

std::int64_t leafOf(std::int64_t v) { return v >> kLeafLog2; }  // arithmetic shift = floor(v / 8)

/// The number of leaves a box touches (a double: no overflow for absurd boxes, which the pair
/// budget then refuses; exact up to 2^53).
double leavesOf(const IndexBox& b) {
    double count = 1;
    for (int a = 0; a < 3; ++a) count *= double(leafOf(b.hi[a]) - leafOf(b.lo[a]) + 1);
    return count;
}

/// floor and ceil of t in [-64, 64] by truncation of a positive number (std::floor and std::ceil
/// are several instructions each without SSE4.1, and they sit in the rasteriser's row setup).
inline int floorSmall(float t) { return int(t + 65.0f) - 65; }
inline int ceilSmall(float t) { return 65 - int(65.0f - t); }

/// row[z] += value(z) for z = 0..7, where q^2(z) = c + z (b2 + z gzz) and value = amp P(sqrt(q^2))
/// inside q^2 < 1, else 0 (a kernel's row; addSphere: a constant's): branch-free, several voxels per
/// instruction. Two versions of the same arithmetic (no fused multiply-add: the same bits): scalar
/// (any target) and SSE2 (every x86-64: 4 voxels at once). An AVX version (8 at once) was slower
/// on the benchmark machine (Xeon, AVX-512): 0.86 s against 0.73 s of CPU time on hilbert.
struct RowScalar {
    static void add(float* row, float c, float b2, float gzz, float amp) {
        for (int z = 0; z < kLeafDim; ++z) {
            const float fz = float(z), q2 = c + fz * (b2 + fz * gzz);
            if (!(q2 < 1.0f)) continue;
            const float q = std::sqrt(std::max(q2, 0.0f)), t = 1.0f - q;
            row[z] += amp * (q < 0.5f ? 1.0f - 6.0f * (q2 * t) : 2.0f * (t * (t * t)));
        }
    }
    /// row[z] += amp where (z - cz)^2 < dz2 (a row of a constant sphere, see addSphereWith).
    static void addSphere(float* row, float cz, float dz2, float amp) {
        for (int z = 0; z < kLeafDim; ++z) {
            const float t = float(z) - cz;
            if (t * t < dz2) row[z] += amp;
        }
    }
};

#if defined(__SSE2__)
struct RowSse2 {
    static void add(float* row, float c, float b2, float gzz, float amp) {
        const __m128 vc = _mm_set1_ps(c), vb = _mm_set1_ps(b2), vg = _mm_set1_ps(gzz), va = _mm_set1_ps(amp);
        const __m128 one = _mm_set1_ps(1.0f);
        for (int h = 0; h < kLeafDim; h += 4) {
            const __m128 z = _mm_setr_ps(float(h), float(h + 1), float(h + 2), float(h + 3));
            const __m128 q2 = _mm_add_ps(vc, _mm_mul_ps(z, _mm_add_ps(vb, _mm_mul_ps(z, vg))));
            const __m128 inside = _mm_cmplt_ps(q2, one);
            const __m128 q = _mm_sqrt_ps(_mm_max_ps(q2, _mm_setzero_ps()));
            const __m128 t = _mm_sub_ps(one, q);
            const __m128 inner = _mm_sub_ps(one, _mm_mul_ps(_mm_set1_ps(6.0f), _mm_mul_ps(q2, t)));
            const __m128 outer = _mm_mul_ps(_mm_set1_ps(2.0f), _mm_mul_ps(t, _mm_mul_ps(t, t)));
            const __m128 near = _mm_cmplt_ps(q, _mm_set1_ps(0.5f));
            const __m128 p = _mm_or_ps(_mm_and_ps(near, inner), _mm_andnot_ps(near, outer));
            const __m128 add = _mm_and_ps(inside, _mm_mul_ps(va, p));
            _mm_storeu_ps(row + h, _mm_add_ps(_mm_loadu_ps(row + h), add));
        }
    }
    static void addSphere(float* row, float cz, float dz2, float amp) {
        const __m128 vc = _mm_set1_ps(cz), vd = _mm_set1_ps(dz2), va = _mm_set1_ps(amp);
        for (int h = 0; h < kLeafDim; h += 4) {
            const __m128 t = _mm_sub_ps(_mm_setr_ps(float(h), float(h + 1), float(h + 2), float(h + 3)), vc);
            const __m128 add = _mm_and_ps(_mm_cmplt_ps(_mm_mul_ps(t, t), vd), va);
            _mm_storeu_ps(row + h, _mm_add_ps(_mm_loadu_ps(row + h), add));
        }
    }
};
#endif

/// The rows [ylo, yhi] of the slices x = 0 .. n - 1 (n <= 8) of a leaf whose lines may meet the
/// ellipsoid |r0 + x gx + Y gy + Z gz| < 1, Y = y - yLeafLo, clipped to [yLeafLo, yLeafHi] (ylo >
/// yhi: none). Slice x: the minimum over Z of |u + Y gy + Z gz|^2 (u = r0 + x gx; a Schur
/// complement) is the quadratic ay Y^2 + 2 by Y + cy, with ay = |gy|^2 - (gy.gz)^2 / |gz|^2,
/// by = u.gy - (u.gz)(gy.gz) / |gz|^2, cy = |u|^2 - (u.gz)^2 / |gz|^2 - 1; its roots widened by
/// one row (the rows' own test is exact, so float rounding here cannot lose a voxel). SSE2: 4
/// slices per instruction (the square root and the divisions of a slice cost more than a row).
inline void sliceRowRanges(const Eigen::Vector3f& r0, const Eigen::Vector3f& gx, const Eigen::Vector3f& gy,
                           const Eigen::Vector3f& gz, int n, int yLeafLo, int yLeafHi, int* ylo, int* yhi) {
    const float gzz = gz.squaredNorm(), invGzz = 1.0f / gzz;  // > 0: G is invertible
    const float gyz = gy.dot(gz), ay = gy.squaredNorm() - gyz * gyz * invGzz;
    if (!(ay > 0.0f)) {  // only for a singular G (never): every row
        for (int x = 0; x < n; ++x) ylo[x] = yLeafLo, yhi[x] = yLeafHi;
        return;
    }
    const float invAy = 1.0f / ay, k = gyz * invGzz;
#if defined(__SSE2__)
    const __m128 vk = _mm_set1_ps(k), vinvGzz = _mm_set1_ps(invGzz), vay = _mm_set1_ps(ay),
                 vinvAy = _mm_set1_ps(invAy), one = _mm_set1_ps(1.0f), lim = _mm_set1_ps(64.0f),
                 c65 = _mm_set1_ps(65.0f);
    for (int h = 0; h < n; h += 4) {
        const __m128 X = _mm_setr_ps(float(h), float(h + 1), float(h + 2), float(h + 3));
        const __m128 u0 = _mm_add_ps(_mm_set1_ps(r0[0]), _mm_mul_ps(X, _mm_set1_ps(gx[0])));
        const __m128 u1 = _mm_add_ps(_mm_set1_ps(r0[1]), _mm_mul_ps(X, _mm_set1_ps(gx[1])));
        const __m128 u2 = _mm_add_ps(_mm_set1_ps(r0[2]), _mm_mul_ps(X, _mm_set1_ps(gx[2])));
        auto dot = [&](float a, float b, float c) {
            return _mm_add_ps(_mm_add_ps(_mm_mul_ps(u0, _mm_set1_ps(a)), _mm_mul_ps(u1, _mm_set1_ps(b))),
                              _mm_mul_ps(u2, _mm_set1_ps(c)));
        };
        const __m128 uz = dot(gz[0], gz[1], gz[2]), uy = dot(gy[0], gy[1], gy[2]);
        const __m128 uu = _mm_add_ps(_mm_add_ps(_mm_mul_ps(u0, u0), _mm_mul_ps(u1, u1)), _mm_mul_ps(u2, u2));
        const __m128 by = _mm_sub_ps(uy, _mm_mul_ps(uz, vk));
        const __m128 cy = _mm_sub_ps(_mm_sub_ps(uu, _mm_mul_ps(_mm_mul_ps(uz, uz), vinvGzz)), one);
        const __m128 dy = _mm_sub_ps(_mm_mul_ps(by, by), _mm_mul_ps(vay, cy));
        const __m128 root = _mm_sqrt_ps(_mm_max_ps(dy, _mm_setzero_ps()));
        const __m128 nby = _mm_sub_ps(_mm_setzero_ps(), by);
        const __m128 tlo = _mm_min_ps(_mm_max_ps(_mm_mul_ps(_mm_sub_ps(nby, root), vinvAy), _mm_sub_ps(_mm_setzero_ps(), lim)), lim);
        const __m128 thi = _mm_min_ps(_mm_max_ps(_mm_mul_ps(_mm_add_ps(nby, root), vinvAy), _mm_sub_ps(_mm_setzero_ps(), lim)), lim);
        // ceil(t) = 65 - int(65 - t) and floor(t) = int(t + 65) - 65 for t in [-64, 64]
        alignas(16) int lo4[4], hi4[4], ok4[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(lo4), _mm_cvttps_epi32(_mm_sub_ps(c65, tlo)));
        _mm_store_si128(reinterpret_cast<__m128i*>(hi4), _mm_cvttps_epi32(_mm_add_ps(thi, c65)));
        _mm_store_si128(reinterpret_cast<__m128i*>(ok4), _mm_castps_si128(_mm_cmpgt_ps(dy, _mm_setzero_ps())));
        for (int j = 0; j < 4 && h + j < n; ++j) {
            ylo[h + j] = ok4[j] ? std::max(yLeafLo, yLeafLo + (65 - lo4[j]) - 1) : yLeafHi + 1;
            yhi[h + j] = std::min(yLeafHi, yLeafLo + (hi4[j] - 65) + 1);
        }
    }
#else
    for (int x = 0; x < n; ++x) {
        const Eigen::Vector3f u = r0 + float(x) * gx;
        const float uz = u.dot(gz), by = u.dot(gy) - uz * k, cy = u.squaredNorm() - uz * uz * invGzz - 1.0f;
        const float dy = by * by - ay * cy;
        if (!(dy > 0.0f)) {
            ylo[x] = yLeafHi + 1, yhi[x] = yLeafHi;
            continue;
        }
        const float root = std::sqrt(dy);
        ylo[x] = std::max(yLeafLo, yLeafLo + ceilSmall(std::clamp((-by - root) * invAy, -64.0f, 64.0f)) - 1);
        yhi[x] = std::min(yLeafHi, yLeafLo + floorSmall(std::clamp((-by + root) * invAy, -64.0f, 64.0f)) + 1);
    }
#endif
}

/// The x and y voxel ranges [lo, hi] of `box` inside the leaf at `origin` (leaf-relative);
/// false when the box misses the leaf on any axis.
inline bool clipToLeaf(const IndexBox& box, const openvdb::Coord& origin, int (&lo)[2], int (&hi)[2]) {
    for (int a = 0; a < 3; ++a) {
        const int l = int(std::max<std::int64_t>(box.lo[a], origin[a]) - origin[a]);
        const int u = int(std::min<std::int64_t>(box.hi[a], origin[a] + kLeafDim - 1) - origin[a]);
        if (l > u) return false;
        if (a < 2) lo[a] = l, hi[a] = u;
    }
    return true;
}

/// Adds one kernel splat to a leaf buffer (offset = 64 x + 8 y + z, the LeafNode layout).
///
/// Rows along z are evaluated whole: for a row (x, y) that meets the ellipsoid, all 8 voxels at
/// once by Row::add (RowSse2: branch-free SSE2; RowScalar: the same arithmetic, one at a time):
///   r(z) = r_xy + z g_z,  q^2(z) = |r_xy|^2 + z (2 r_xy.g_z + z |g_z|^2),
///   value(z) = amplitude P(sqrt(q^2)) where q^2 < 1.
/// Only the rows' range per x slice is found analytically (the ellipse of the slice).
/// Rows whose bit (8 x + y) is set in `skipRows` are left alone (settled voxels, see settledRows).
template <class Row>
inline void addSplatWith(const Splat& s, const IndexBox& box, const openvdb::Coord& origin, double voxel,
                         std::uint64_t skipRows, float* buf) {
    int lo[2], hi[2];
    if (!clipToLeaf(box, origin, lo, hi)) return;
    // r(x, y, z) = G (p(x, y, z) - centre) = r0 + x gx + y gy + z gz, in float relative to the
    // centre (computed in double first: exact for scenes far from the origin).
    Eigen::Vector3d d0;
    d0[0] = double(origin[0] + lo[0]) * voxel - s.centre[0];
    d0[1] = double(origin[1] + lo[1]) * voxel - s.centre[1];
    d0[2] = double(origin[2]) * voxel - s.centre[2];
    const Eigen::Vector3f r0 = s.g * d0.cast<float>();
    const Eigen::Vector3f gx = s.g.col(0) * float(voxel), gy = s.g.col(1) * float(voxel),
                          gz = s.g.col(2) * float(voxel);
    const float amp = s.amplitude;
    const float gzz = gz.squaredNorm();  // > 0: G is invertible
    const float gyy = gy.squaredNorm(), db2 = 2.0f * gy.dot(gz);
    int ylo[kLeafDim], yhi[kLeafDim];
    sliceRowRanges(r0, gx, gy, gz, hi[0] - lo[0] + 1, lo[1], hi[1], ylo, yhi);
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const int slice = x - lo[0];
        if (ylo[slice] > yhi[slice]) continue;
        const Eigen::Vector3f rx = r0 + float(slice) * gx;
        // Along y, by differences: c(y + 1) = c(y) + dc, dc += 2 |gy|^2; b2(y + 1) = b2(y) + 2 gy.gz.
        const Eigen::Vector3f r = rx + float(ylo[slice] - lo[1]) * gy;
        float c = r.squaredNorm(), dc = 2.0f * r.dot(gy) + gyy, b2 = 2.0f * r.dot(gz);
        for (int y = ylo[slice]; y <= yhi[slice]; ++y, c += dc, dc += 2.0f * gyy, b2 += db2) {
            if (b2 * b2 <= 4.0f * gzz * (c - 1.0f)) continue;  // the row's line misses the ellipsoid
            if ((skipRows >> ((x << 3) + y)) & 1u) continue;
            Row::add(buf + (x << 6) + (y << 3), c, b2, gzz, amp);
        }
    }
}

/// Adds one constant splat (Wang's interior fill: amplitude inside the sphere of radius
/// halfExtent about the centre; its G is I / radius) to a leaf buffer, in voxel units relative to
/// the leaf origin: voxel (x, y, z) is inside where (z - cz)^2 < R^2 - ((x - cx)^2 + (y - cy)^2).
/// Cheaper than the general ellipsoid (no matrix, no slice ranges: 6 % fewer instructions in a
/// whole fluid_cube frame): constants are most of the splats of a frame with an interior. They
/// are summed in pass 1, before any row is settled, so there is no skip mask.
template <class Row>
inline void addSphereWith(const Splat& s, const IndexBox& box, const openvdb::Coord& origin, double voxel, float* buf) {
    int lo[2], hi[2];
    if (!clipToLeaf(box, origin, lo, hi)) return;
    const float cx = float(s.centre[0] / voxel - double(origin[0])), cy = float(s.centre[1] / voxel - double(origin[1])),
                cz = float(s.centre[2] / voxel - double(origin[2]));
    const float radius = float(double(s.halfExtent[0]) / voxel), r2 = radius * radius;
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const float dx = float(x) - cx, dx2 = dx * dx;
        if (!(dx2 < r2)) continue;
        for (int y = lo[1]; y <= hi[1]; ++y) {
            const float dy = float(y) - cy, dxy2 = dx2 + dy * dy;
            if (!(dxy2 < r2)) continue;
            Row::addSphere(buf + (x << 6) + (y << 3), cz, r2 - dxy2, s.amplitude);
        }
    }
}

using AddSplatFn = void (*)(const Splat&, const IndexBox&, const openvdb::Coord&, double, std::uint64_t, float*);

void addSplatScalar(const Splat& s, const IndexBox& b, const openvdb::Coord& o, double v, std::uint64_t skip,
                    float* buf) {
    if (s.constant) return addSphereWith<RowScalar>(s, b, o, v, buf);
    addSplatWith<RowScalar>(s, b, o, v, skip, buf);
}
#if defined(__SSE2__)
void addSplatSse2(const Splat& s, const IndexBox& b, const openvdb::Coord& o, double v, std::uint64_t skip,
                  float* buf) {
    if (s.constant) return addSphereWith<RowSse2>(s, b, o, v, buf);
    addSplatWith<RowSse2>(s, b, o, v, skip, buf);
}
#endif

/// SSE2 where the target has it and `simd` is set, else the scalar version (the tests compare
/// them: the same bits).
AddSplatFn selectAddSplat(bool simd) {
    if (!simd) return addSplatScalar;
#if defined(__SSE2__)
    return addSplatSse2;
#else
    return addSplatScalar;
#endif
}

/// The tile value of a deep-interior leaf touched by constant splats only, or 0 when the leaf
/// must be evaluated voxel by voxel: the field of the constant splats at the leaf's centre or at
/// one of its 8 corner voxels is not above options.interiorTileAbove.
float deepInteriorValue(const FieldSplats& fs, const std::uint32_t* first, const std::uint32_t* last,
                        const openvdb::Coord& origin, const RasteriseOptions& o) {
    // r_k = G (x_k - centre) = r_0 + f_x a_x + f_y a_y + f_z a_z at the probes x_k = origin +
    // 7 (f_x, f_y, f_z) voxels, f in {0, 1/2, 1}: one matrix product per splat, in float.
    static constexpr float kProbe[9][3] = {{0.5f, 0.5f, 0.5f}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1},
                                           {1, 1, 0},          {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
    const double v = o.voxelSize;
    const float span = float((kLeafDim - 1) * v);
    // 9 probes per splat until all 9 sums are above the threshold (checked every 16 splats),
    // then the centre's alone (the tile value): the same sums in the same order.
    double sum[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    const Eigen::Vector3d corner(origin.x() * v, origin.y() * v, origin.z() * v);
    const std::uint32_t* p = first;
    while (p != last) {
        const std::uint32_t* end = last - p > 16 ? p + 16 : last;
        for (; p != end; ++p) {
            const Splat& s = fs.splats[*p];
            const Eigen::Vector3f r0 = s.g * (corner - s.centre).cast<float>();
            const Eigen::Vector3f ax = s.g.col(0) * span, ay = s.g.col(1) * span, az = s.g.col(2) * span;
            for (int k = 0; k < 9; ++k) {
                const Eigen::Vector3f r = r0 + kProbe[k][0] * ax + kProbe[k][1] * ay + kProbe[k][2] * az;
                if (r.squaredNorm() < 1.0f) sum[k] += s.amplitude;
            }
        }
        if (std::all_of(sum, sum + 9, [&](double value) { return value > o.interiorTileAbove; })) break;
    }
    for (; p != last; ++p) {
        const Splat& s = fs.splats[*p];
        const Eigen::Vector3f r0 = s.g * (corner - s.centre).cast<float>();
        const Eigen::Vector3f r = r0 + 0.5f * (s.g.col(0) * span) + 0.5f * (s.g.col(1) * span) + 0.5f * (s.g.col(2) * span);
        if (r.squaredNorm() < 1.0f) sum[0] += s.amplitude;
    }
    for (double value : sum)
        if (!(value > o.interiorTileAbove)) return 0.0f;
    return float(sum[0]);
}

/// The splats touching each leaf: leaf origins in ascending (x, y, z) leaf order, and for leaf L
/// the splat indices splat[start[L] .. start[L + 1]) in ascending order (deterministic sums).
struct LeafBins {
    std::vector<openvdb::Coord> origin;
    std::vector<std::size_t> start;
    std::vector<std::uint32_t> splat;
};

/// The rows (bit 8 x + y) of a leaf whose 8 voxels are above iso with their 26 neighbours, from
/// m[x + 1][y + 1] bit z + 1: voxel (x, y, z) of the 10^3 block around the leaf is above iso
/// (an erosion by the 3^3 box, one axis after the other).
std::uint64_t erodedRows(const std::uint16_t (&m)[10][10]) {
    std::uint16_t ez[10][10], ey[10][8];
    for (int px = 0; px < 10; ++px)
        for (int py = 0; py < 10; ++py) ez[px][py] = m[px][py] & std::uint16_t(m[px][py] << 1) & (m[px][py] >> 1);
    for (int px = 0; px < 10; ++px)
        for (int y = 0; y < kLeafDim; ++y) ey[px][y] = ez[px][y] & ez[px][y + 1] & ez[px][y + 2];
    std::uint64_t rows = 0;
    for (int x = 0; x < kLeafDim; ++x)
        for (int y = 0; y < kLeafDim; ++y) {
            const unsigned e = ey[x][y] & ey[x + 1][y] & ey[x + 2][y];
            if (((e >> 1) & 0xFFu) == 0xFFu) rows |= std::uint64_t(1) << ((x << 3) + y);
        }
    return rows;
}

/// The rows (bit 8 x + y) of leaf L whose 8 voxels are settled: the voxel and its 26 neighbours
/// all hold a constant fill above `iso` (the values after pass 1: a deep-interior tile counts as
/// above, a voxel of no leaf as below). Kernels only add to the field (rounding is monotonic), so
/// a settled voxel stays inside, and every cell of the mesher that has it as a corner has all its
/// corners inside: its value cannot move the surface, and its kernel rows can be skipped.
std::uint64_t settledRows(const LeafBins& bins, std::size_t L, const std::vector<LeafT*>& leaves,
                          const std::vector<float>& tiles, float iso) {
    // 1. The leaf's own voxels, the block's rim taken as above: no rows here, none at all
    //    (most leaves near the surface stop here, before the 26 neighbour look-ups).
    const float* own = leaves[L]->buffer().data();
    std::uint16_t m[10][10];
    for (int px = 0; px < 10; ++px)
        for (int py = 0; py < 10; ++py) {
            if (px == 0 || px == 9 || py == 0 || py == 9) {
                m[px][py] = 0x3FF;
                continue;
            }
            const float* row = own + ((px - 1) << 6) + ((py - 1) << 3);
            std::uint16_t bits = 0x201;
            for (int z = 0; z < kLeafDim; ++z) bits |= std::uint16_t((row[z] > iso) << (z + 1));
            m[px][py] = bits;
        }
    if (erodedRows(m) == 0) return 0;
    // 2. The rim from the 26 neighbours: a deep-interior tile is above, no leaf is below.
    static const std::vector<float> kAbove(LeafT::SIZE, std::numeric_limits<float>::infinity());
    const float* nb[3][3][3];  // nullptr: no values (background 0)
    const openvdb::Coord& origin = bins.origin[L];
    for (int dx = 0; dx < 3; ++dx)
        for (int dy = 0; dy < 3; ++dy)
            for (int dz = 0; dz < 3; ++dz) {
                const openvdb::Coord o = origin.offsetBy((dx - 1) * kLeafDim, (dy - 1) * kLeafDim, (dz - 1) * kLeafDim);
                const auto it = std::lower_bound(bins.origin.begin(), bins.origin.end(), o);
                const float* p = nullptr;
                if (it != bins.origin.end() && *it == o) {
                    const std::size_t k = std::size_t(it - bins.origin.begin());
                    p = tiles[k] > 0.0f ? kAbove.data() : leaves[k] ? leaves[k]->buffer().data() : nullptr;
                }
                nb[dx][dy][dz] = p;
            }
    for (int px = 0; px < 10; ++px)
        for (int py = 0; py < 10; ++py) {
            const int x = px - 1, y = py - 1;
            const int dx = x < 0 ? 0 : x < kLeafDim ? 1 : 2, dy = y < 0 ? 0 : y < kLeafDim ? 1 : 2;
            const int row = ((x & 7) << 6) + ((y & 7) << 3);
            std::uint16_t bits = dx == 1 && dy == 1 ? std::uint16_t(m[px][py] & 0x1FE) : std::uint16_t(0);
            for (int dz = 0; dz < 3; ++dz) {
                const float* p = nb[dx][dy][dz];
                if (!p || (dz == 1 && dx == 1 && dy == 1)) continue;
                if (dz == 1) {
                    for (int z = 0; z < kLeafDim; ++z) bits |= std::uint16_t((p[row + z] > iso) << (z + 1));
                } else {
                    bits |= std::uint16_t((p[row + (dz == 0 ? 7 : 0)] > iso) << (dz == 0 ? 0 : 9));
                }
            }
            m[px][py] = bits;
        }
    return erodedRows(m);
}

template <class Fn>
void forEachLeafOf(const IndexBox& b, Fn&& fn) {
    for (std::int64_t lx = leafOf(b.lo[0]); lx <= leafOf(b.hi[0]); ++lx)
        for (std::int64_t ly = leafOf(b.lo[1]); ly <= leafOf(b.hi[1]); ++ly)
            for (std::int64_t lz = leafOf(b.lo[2]); lz <= leafOf(b.hi[2]); ++lz) fn(lx, ly, lz);
}

/// Bins the (leaf, splat) pairs. Where the leaves' bounding box has at most 8 cells per pair, a
/// counting sort over that box (4 bytes a cell and chunk: memory bounded by the work); otherwise (a
/// sparse scene: two droplets far apart) a sort of (key, splat) pairs. Both give the same bins.
LeafBins binSplatsByLeaf(const std::vector<IndexBox>& boxes, const std::int64_t leafLo[3],
                         const std::int64_t leafHi[3], std::size_t pairCount) {
    const std::int64_t dim[3] = {leafHi[0] - leafLo[0] + 1, leafHi[1] - leafLo[1] + 1, leafHi[2] - leafLo[2] + 1};
    const double cells = double(dim[0]) * double(dim[1]) * double(dim[2]);
    LeafBins bins;
    bins.splat.resize(pairCount);
    auto originOf = [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
        return openvdb::Coord(int(lx * kLeafDim), int(ly * kLeafDim), int(lz * kLeafDim));
    };
    // Splats in C contiguous chunks, counted and filled in parallel: cell c holds chunk 0's
    // splats, then chunk 1's, ...: ascending whatever C is (C only bounds the memory).
    std::size_t chunks = std::min<std::size_t>(
        {8, std::size_t(std::max(1, tbb::this_task_arena::max_concurrency())), (boxes.size() + 4095) / 4096 + 1});
    const double budget = 8.0 * double(pairCount) + 4096.0;  // cells x chunks
    while (chunks > 1 && cells * double(chunks) > budget) --chunks;
    if (cells * double(chunks) <= budget && pairCount < std::size_t(UINT32_MAX)) {
        auto cellOf = [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
            return std::size_t(((lx - leafLo[0]) * dim[1] + (ly - leafLo[1])) * dim[2] + (lz - leafLo[2]));
        };
        const std::size_t perChunk = (boxes.size() + chunks - 1) / chunks;
        std::vector<std::vector<std::uint32_t>> slot(chunks, std::vector<std::uint32_t>(std::size_t(cells), 0));
        tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
            const std::size_t end = std::min(boxes.size(), (k + 1) * perChunk);
            for (std::size_t i = k * perChunk; i < end; ++i)
                forEachLeafOf(boxes[i], [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
                    ++slot[k][cellOf(lx, ly, lz)];
                });
        });
        std::size_t total = 0;  // counts -> first write position of each chunk in each cell
        for (std::int64_t lx = leafLo[0]; lx <= leafHi[0]; ++lx)
            for (std::int64_t ly = leafLo[1]; ly <= leafHi[1]; ++ly)
                for (std::int64_t lz = leafLo[2]; lz <= leafHi[2]; ++lz) {
                    const std::size_t c = cellOf(lx, ly, lz), before = total;
                    for (std::size_t k = 0; k < chunks; ++k) {
                        const std::uint32_t n = slot[k][c];
                        slot[k][c] = std::uint32_t(total);
                        total += n;
                    }
                    if (total == before) continue;
                    bins.origin.push_back(originOf(lx, ly, lz));
                    bins.start.push_back(before);
                }
        bins.start.push_back(total);
        tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
            const std::size_t end = std::min(boxes.size(), (k + 1) * perChunk);
            for (std::size_t i = k * perChunk; i < end; ++i)
                forEachLeafOf(boxes[i], [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
                    bins.splat[slot[k][cellOf(lx, ly, lz)]++] = std::uint32_t(i);
                });
        });
        return bins;
    }
    // Sparse: sort (key, splat) pairs, keys = leaf coordinates relative to the lowest leaf.
    auto keyOf = [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
        return (std::uint64_t(lx - leafLo[0]) << (2 * kKeyBits)) | (std::uint64_t(ly - leafLo[1]) << kKeyBits) |
               std::uint64_t(lz - leafLo[2]);
    };
    std::vector<std::uint64_t> offsets(boxes.size() + 1, 0);
    for (std::size_t i = 0; i < boxes.size(); ++i) offsets[i + 1] = offsets[i] + std::uint64_t(leavesOf(boxes[i]));
    std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs(pairCount);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, boxes.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
            std::uint64_t w = offsets[i];
            forEachLeafOf(boxes[i], [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
                pairs[w++] = {keyOf(lx, ly, lz), std::uint32_t(i)};
            });
        }
    });
    tbb::parallel_sort(pairs.begin(), pairs.end());  // a total order: deterministic
    const std::uint64_t mask = (std::uint64_t(1) << kKeyBits) - 1;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
        const std::uint64_t key = pairs[p].first;
        if (p == 0 || key != pairs[p - 1].first) {
            bins.origin.push_back(originOf(std::int64_t(key >> (2 * kKeyBits)) + leafLo[0],
                                           std::int64_t((key >> kKeyBits) & mask) + leafLo[1],
                                           std::int64_t(key & mask) + leafLo[2]));
            bins.start.push_back(p);
        }
        bins.splat[p] = pairs[p].second;
    }
    bins.start.push_back(pairs.size());
    return bins;
}

}  // namespace _internal

openvdb::FloatGrid::Ptr rasteriseField(const FieldSplats& fs, const RasteriseOptions& o, SurfaceSize* size) {
    using namespace _internal;
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
    grid->setTransform(surfaceTransform(o.voxelSize));
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->setName("density");
    const std::size_t n = fs.splats.size();
    if (n == 0) return grid;
    const double invVoxel = 1.0 / o.voxelSize;

    // 1. Index boxes, the leaf range and the number of (leaf, splat) pairs.
    std::vector<IndexBox> boxes(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) boxes[i] = splatBox(fs.splats[i], invVoxel);
    });
    std::int64_t leafLo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, leafHi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
    double visits = 0;  // (leaf, splat) pairs
    for (const IndexBox& b : boxes) {
        for (int a = 0; a < 3; ++a) {
            leafLo[a] = std::min(leafLo[a], leafOf(b.lo[a]));
            leafHi[a] = std::max(leafHi[a], leafOf(b.hi[a]));
        }
        visits += leavesOf(b);
    }
    // About 64 splats touch a leaf where kernels overlap most: the pairs follow --max-voxels, at
    // most 4e8 (8 GB) whatever it says; the memory guard sees them first.
    SurfaceSize need;
    need.particles = n;
    need.leafVisits = visits;
    need.levelSet = o.levelSet;
    checkSurfaceMemory(need, o.memoryLimitBytes);
    const double maxVisits = std::min(4.0e8, std::max(1.0e6, 64.0 * o.maxVoxels / 512.0));
    if (visits > maxVisits)
        throw MemoryLimitError("voxel size " + formatCount(o.voxelSize) + " is too small for these particles: " +
                               formatCount(visits) + " leaf visits (limit " + formatCount(maxVisits) +
                               ", from the voxel cap " + formatCount(o.maxVoxels) + "); use a larger voxel size");
    for (int a = 0; a < 3; ++a)
        if (leafHi[a] - leafLo[a] > kKeyMax)
            throw UsageError("the fluid spans more than " + std::to_string(kKeyMax * kLeafDim) +
                             " voxels along an axis at voxel size " + std::to_string(o.voxelSize) +
                             "; use a larger --voxel-size");
    // 2.-3. The splats of every leaf, in splat order; the memory guard with the allocated voxels.
    const LeafBins bins = binSplatsByLeaf(boxes, leafLo, leafHi, std::size_t(visits));
    const std::size_t leafCount = bins.origin.size();
    auto splatsOf = [&](std::size_t L) {
        return std::make_pair(bins.splat.data() + bins.start[L], bins.splat.data() + bins.start[L + 1]);
    };
    auto hasKernel = [&](std::size_t L) {
        const auto [first, last] = splatsOf(L);
        return std::any_of(first, last, [&](std::uint32_t i) { return !fs.splats[i].constant; });
    };
    const std::size_t kernelLeaves = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, leafCount, 256), std::size_t(0),
        [&](const tbb::blocked_range<std::size_t>& r, std::size_t count) {
            for (std::size_t L = r.begin(); L < r.end(); ++L) count += hasKernel(L);
            return count;
        },
        std::plus<std::size_t>());
    need.allocatedVoxels = double(leafCount) * 512.0;
    need.kernelVoxels = double(kernelLeaves) * 512.0;
    if (size) *size = need;
    if (need.allocatedVoxels > o.maxVoxels)
        throw MemoryLimitError("the colour field would allocate " + formatCount(need.allocatedVoxels) +
                               " voxels (the voxel cap is " + formatCount(o.maxVoxels) + "); use a larger voxel size");
    checkSurfaceMemory(need, o.memoryLimitBytes);

    // 4. Pass 1, per leaf in parallel: a leaf of constant splats only is a deep-interior tile
    //    or is summed whole; otherwise its constant splats (the L/N fill) are summed first, in
    //    index order, and its 512 values kept for the kernels of pass 3.
    std::vector<LeafT*> leaves(leafCount, nullptr);
    std::vector<float> tiles(leafCount, 0.0f);           // > 0: the leaf is a deep-interior tile
    std::vector<std::uint8_t> hasKernels(leafCount, 0);  // 1: the leaf waits for pass 3
    const AddSplatFn addSplat = selectAddSplat(o.simdRows);
    // Interruption: a range of leaves asks the host and, told to stop, skips its work (and so do
    // the ranges after it); the leaves made so far are freed before Interrupted is thrown.
    std::atomic<bool> stop{false};
    const auto stopping = [&] {
        if (!stop.load(std::memory_order_relaxed) && o.interrupt && *o.interrupt && (*o.interrupt)()) stop = true;
        return stop.load(std::memory_order_relaxed);
    };
    const auto throwIfStopped = [&] {
        if (!stop) return;
        for (LeafT* leaf : leaves) delete leaf;
        throw Interrupted("interrupted during rasterise");
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount, 4), [&](const tbb::blocked_range<std::size_t>& r) {
        if (stopping()) return;
        float buf[LeafT::SIZE];
        for (std::size_t L = r.begin(); L < r.end(); ++L) {
            const openvdb::Coord& origin = bins.origin[L];
            const auto [first, last] = splatsOf(L);
            const bool kernels = hasKernel(L);
            if (!kernels && std::isfinite(o.interiorTileAbove)) {
                const float tile = deepInteriorValue(fs, first, last, origin, o);
                if (tile > 0.0f) { tiles[L] = tile; continue; }
            }
            std::fill(buf, buf + LeafT::SIZE, 0.0f);
            for (const std::uint32_t* i = first; i != last; ++i)
                if (fs.splats[*i].constant) addSplat(fs.splats[*i], boxes[*i], origin, o.voxelSize, 0, buf);
            if (kernels) {
                leaves[L] = new LeafT(origin, 0.0f, false);
                std::copy(buf, buf + LeafT::SIZE, leaves[L]->buffer().data());
                hasKernels[L] = 1;
                continue;
            }
            if (std::none_of(buf, buf + LeafT::SIZE, [](float v) { return v > 0.0f; })) continue;
            auto* leaf = new LeafT(origin, 0.0f, false);
            for (openvdb::Index k = 0; k < LeafT::SIZE; ++k)
                if (buf[k] > 0.0f) leaf->setValueOn(k, buf[k]);
            leaves[L] = leaf;
        }
    });
    throwIfStopped();
    // 5. Pass 2 (reads pass 1's values only): the settled rows of every leaf with kernels.
    std::vector<std::uint64_t> skip(leafCount, 0);
    if (std::isfinite(o.skipSettledAbove)) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount, 16), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t L = r.begin(); L < r.end(); ++L)
                if (hasKernels[L]) skip[L] = settledRows(bins, L, leaves, tiles, float(o.skipSettledAbove));
        });
    }
    // 6. Pass 3: the kernel splats, in index order, on the rows not settled; a leaf settled
    //    whole becomes a tile of its centre value (above iso, like the deep-interior tiles).
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount, 4), [&](const tbb::blocked_range<std::size_t>& r) {
        if (stopping()) return;
        for (std::size_t L = r.begin(); L < r.end(); ++L) {
            if (!hasKernels[L]) continue;
            LeafT* leaf = leaves[L];
            float* buf = leaf->buffer().data();
            if (skip[L] == ~std::uint64_t(0)) {
                tiles[L] = buf[(4 << 6) + (4 << 3) + 4];
                delete leaf;
                leaves[L] = nullptr;
                continue;
            }
            const auto [first, last] = splatsOf(L);
            for (const std::uint32_t* i = first; i != last; ++i)
                if (!fs.splats[*i].constant) addSplat(fs.splats[*i], boxes[*i], bins.origin[L], o.voxelSize, skip[L], buf);
            bool any = false;
            for (openvdb::Index k = 0; k < LeafT::SIZE; ++k)
                if (buf[k] > 0.0f) leaf->setValueOn(k), any = true;
            if (!any) {
                delete leaf;
                leaves[L] = nullptr;
            }
        }
    });

    throwIfStopped();
    // 7. Insert the leaves in key order (serial: the tree is not thread-safe to grow).
    auto& tree = grid->tree();
    for (std::size_t L = 0; L < leafCount; ++L) {
        if (leaves[L]) tree.addLeaf(leaves[L]);
        else if (tiles[L] > 0.0f) tree.addTile(1, bins.origin[L], tiles[L], true);  // level 1: one leaf's 8^3 voxels
    }
    return grid;
}

}  // namespace aniso
