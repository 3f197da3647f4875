#include "vdb/SplatRows.h"

#include "vdb/SplatRowKernels.h"

#include <algorithm>
#include <cmath>

namespace aniso {
namespace raster {

namespace {

/// floor and ceil of t in [-64, 64] by truncation of a positive number (std::floor and std::ceil
/// are several instructions each without SSE4.1, and they sit in the rasteriser's row setup).
inline int floorSmall(float t) { return int(t + 65.0f) - 65; }
inline int ceilSmall(float t) { return 65 - int(65.0f - t); }

/// The row kernels as the setup below calls them: inlined for scalar and SSE2, through the AVX2
/// TU (SplatRowsAvx2.cc, one call per splat and leaf) for AVX2: the setup gathers a splat's rows
/// first (KernelRows, SphereRows), the kernel adds them all. Timings in bench/profile.md.
struct ScalarKernels {
    static void kernel(const KernelRows& r, float* buf) { addKernelRowsWith<RowScalar>(r, buf); }
    static void sphere(const SphereRows& r, float* buf) { addSphereRowsWith<RowScalar>(r, buf); }
};
#if defined(__SSE2__)
struct Sse2Kernels {
    static void kernel(const KernelRows& r, float* buf) { addKernelRowsWith<RowSse2>(r, buf); }
    static void sphere(const SphereRows& r, float* buf) { addSphereRowsWith<RowSse2>(r, buf); }
};
#endif
#if defined(ANISO_HAVE_AVX2_ROWS)
struct Avx2Kernels {
    static void kernel(const KernelRows& r, float* buf) { addKernelRowsAvx2(r, buf); }
    static void sphere(const SphereRows& r, float* buf) { addSphereRowsAvx2(r, buf); }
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
/// once by Kernels::kernel (vdb/SplatRowKernels.h; every version the same arithmetic):
///   r(z) = r_xy + z g_z,  q^2(z) = |r_xy|^2 + z (2 r_xy.g_z + z |g_z|^2),
///   value(z) = amplitude P(sqrt(q^2)) where q^2 < 1.
/// Only the rows' range per x slice is found analytically (the ellipse of the slice); the rows
/// are gathered first (c = |r_xy|^2, b2 = 2 r_xy.g_z), then added in one call.
/// Rows whose bit (8 x + y) is set in `skipRows` are left alone (settled voxels, see settledRows).
template <class Kernels>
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
    KernelRows rows;
    rows.amp = s.amplitude;
    const float gzz = rows.gzz = gz.squaredNorm();  // > 0: G is invertible
    const float gyy = gy.squaredNorm(), db2 = 2.0f * gy.dot(gz);
    int ylo[kLeafDim], yhi[kLeafDim];
    sliceRowRanges(r0, gx, gy, gz, hi[0] - lo[0] + 1, lo[1], hi[1], ylo, yhi);
    int n = 0;
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const int slice = x - lo[0];
        if (ylo[slice] > yhi[slice]) continue;
        const Eigen::Vector3f rx = r0 + float(slice) * gx;
        // Along y, by differences: c(y + 1) = c(y) + dc, dc += 2 |gy|^2; b2(y + 1) = b2(y) + 2 gy.gz.
        const Eigen::Vector3f r = rx + float(ylo[slice] - lo[1]) * gy;
        float c = r.squaredNorm(), dc = 2.0f * r.dot(gy) + gyy, b2 = 2.0f * r.dot(gz);
        // Branch-free: every row is written at n, kept (n advances) when its line meets the
        // ellipsoid and it is not skipped (at most 64 rows, so n < 64 at every write).
        for (int y = ylo[slice]; y <= yhi[slice]; ++y, c += dc, dc += 2.0f * gyy, b2 += db2) {
            rows.offset[n] = std::uint16_t((x << 6) + (y << 3));
            rows.c[n] = c;
            rows.b2[n] = b2;
            const bool meets = !(b2 * b2 <= 4.0f * gzz * (c - 1.0f));
            n += int(meets) & int(~(skipRows >> ((x << 3) + y)) & 1u);
        }
    }
    rows.count = n;
    if (n > 0) Kernels::kernel(rows, buf);
}

/// Adds one constant splat (Wang's interior fill: amplitude inside the sphere of radius
/// halfExtent about the centre; its G is I / radius) to a leaf buffer, in voxel units relative to
/// the leaf origin: voxel (x, y, z) is inside where (z - cz)^2 < R^2 - ((x - cx)^2 + (y - cy)^2).
/// Cheaper than the general ellipsoid (no matrix, no slice ranges: 6 % fewer instructions in a
/// whole fluid_cube frame): constants are most of the splats of a frame with an interior. They
/// are summed in pass 1, before any row is settled, so there is no skip mask.
template <class Kernels>
inline void addSphereWith(const Splat& s, const IndexBox& box, const openvdb::Coord& origin, double voxel, float* buf) {
    int lo[2], hi[2];
    if (!clipToLeaf(box, origin, lo, hi)) return;
    const float cx = float(s.centre[0] / voxel - double(origin[0])), cy = float(s.centre[1] / voxel - double(origin[1])),
                cz = float(s.centre[2] / voxel - double(origin[2]));
    const float radius = float(double(s.halfExtent[0]) / voxel), r2 = radius * radius;
    SphereRows rows;
    rows.cz = cz;
    rows.amp = s.amplitude;
    int n = 0;
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const float dx = float(x) - cx, dx2 = dx * dx;
        if (!(dx2 < r2)) continue;
        for (int y = lo[1]; y <= hi[1]; ++y) {  // branch-free, as in addSplatWith
            const float dy = float(y) - cy, dxy2 = dx2 + dy * dy;
            rows.offset[n] = std::uint16_t((x << 6) + (y << 3));
            rows.dz2[n] = r2 - dxy2;
            n += int(dxy2 < r2);
        }
    }
    rows.count = n;
    if (n > 0) Kernels::sphere(rows, buf);
}

template <class Kernels>
void addSplatUsing(const Splat& s, const IndexBox& b, const openvdb::Coord& o, double v, std::uint64_t skip, float* buf) {
    if (s.constant) return addSphereWith<Kernels>(s, b, o, v, buf);
    addSplatWith<Kernels>(s, b, o, v, skip, buf);
}

}  // namespace

void addSplatScalar(const Splat& s, const IndexBox& b, const openvdb::Coord& o, double v, std::uint64_t skip,
                    float* buf) {
    addSplatUsing<ScalarKernels>(s, b, o, v, skip, buf);
}

AddSplatFn selectAddSplat(RowCode code) {
    switch (usableRowCode(code)) {
#if defined(ANISO_HAVE_AVX2_ROWS)
    case RowCode::Avx2: return addSplatUsing<Avx2Kernels>;
#endif
#if defined(__SSE2__)
    case RowCode::Sse2: return addSplatUsing<Sse2Kernels>;
#endif
    default: return addSplatScalar;
    }
}

}  // namespace raster

RowCode fastestRowCode() {
#if defined(ANISO_HAVE_AVX2_ROWS)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return RowCode::Avx2;
#endif
#if defined(__SSE2__)
    return RowCode::Sse2;
#else
    return RowCode::Scalar;
#endif
}

RowCode usableRowCode(RowCode requested) {
    const RowCode fastest = fastestRowCode();
    if (requested == RowCode::Fastest) return fastest;
    if (requested == RowCode::Avx2 && fastest != RowCode::Avx2) return fastest;
    if (requested == RowCode::Sse2 && fastest == RowCode::Scalar) return fastest;
    return requested;
}

}  // namespace aniso
