#include "vdb/SplatRows.h"

#include "core/CpuFeatures.h"
#include "vdb/SplatRowKernels.h"

#include <algorithm>
#include <cmath>

namespace aniso {
namespace raster {

namespace {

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

/// The rows of slices x = lo[0] .. hi[0] (leaf-relative) from their ranges [ylo, yhi] (indexed
/// x - lo[0]), gathered into `rows` (c = |r_xy|^2, b2 = 2 r_xy.g_z at z = 0): those whose line
/// meets the ellipsoid (b2^2 > 4 gzz (c - 1)) and whose bit 8 x + y of `skipRows` is clear. Along
/// y by differences: c(y + 1) = c(y) + dc, dc += 2 |gy|^2; b2(y + 1) = b2(y) + 2 gy.gz, from each
/// slice's first row. Returns the number of rows. The rows' order does not matter (each is
/// added to its own voxels); each row's c and b2 are the same floats whatever the order.
inline int gatherKernelRows(const KernelSetup& s, const Eigen::Vector3f& r0, const int (&lo)[2], const int (&hi)[2],
                            const int* ylo, const int* yhi, std::uint64_t skipRows, KernelRows& rows) {
    const float gzz = s.gzz, gyy = s.gyy, db2 = s.db2;
    const int slices = hi[0] - lo[0] + 1;
#if defined(__SSE2__)
    // SSE2: 4 slices a lane each, their recurrences side by side (the same float operations as
    // the scalar loop below, lane by lane); step t is row ylo + t of every lane's slice.
    alignas(16) float c0[kLeafDim], dc0[kLeafDim], b20[kLeafDim];
    int len[kLeafDim], base[kLeafDim];
    unsigned keep[kLeafDim];
    for (int slice = 0; slice < kLeafDim; ++slice) {
        len[slice] = 0, c0[slice] = dc0[slice] = b20[slice] = 0.0f, keep[slice] = 0, base[slice] = 0;
        if (slice >= slices || ylo[slice] > yhi[slice]) continue;
        const int x = lo[0] + slice;
        const Eigen::Vector3f r = (r0 + float(slice) * s.gx) + float(ylo[slice] - lo[1]) * s.gy;
        c0[slice] = r.squaredNorm(), dc0[slice] = 2.0f * r.dot(s.gy) + gyy, b20[slice] = 2.0f * r.dot(s.gz);
        len[slice] = yhi[slice] - ylo[slice] + 1;
        keep[slice] = (~unsigned(skipRows >> (x << 3)) & 0xffu) >> ylo[slice];  // bit t: row ylo + t not settled
        base[slice] = (x << 6) + (ylo[slice] << 3);
    }
    const __m128 step = _mm_set1_ps(2.0f * gyy), vdb2 = _mm_set1_ps(db2), four = _mm_set1_ps(4.0f * gzz),
                 one = _mm_set1_ps(1.0f);
    int n = 0;
    for (int h = 0; h < slices; h += 4) {
        const int most = std::max(std::max(len[h], len[h + 1]), std::max(len[h + 2], len[h + 3]));
        __m128 c = _mm_load_ps(c0 + h), dc = _mm_load_ps(dc0 + h), b2 = _mm_load_ps(b20 + h);
        for (int t = 0; t < most; ++t, c = _mm_add_ps(c, dc), dc = _mm_add_ps(dc, step), b2 = _mm_add_ps(b2, vdb2)) {
            // meets: not (b2^2 <= 4 gzz (c - 1)), as the scalar test (true for NaN too)
            const int meets = _mm_movemask_ps(_mm_cmpnle_ps(_mm_mul_ps(b2, b2), _mm_mul_ps(four, _mm_sub_ps(c, one))));
            alignas(16) float cs[4], bs[4];
            _mm_store_ps(cs, c);
            _mm_store_ps(bs, b2);
            for (int j = 0; j < 4; ++j) {  // branch-free: n <= 64 at every write
                rows.offset[n] = std::uint16_t(base[h + j] + (t << 3));
                rows.c[n] = cs[j];
                rows.b2[n] = bs[j];
                n += (meets >> j) & int(t < len[h + j]) & int(keep[h + j] >> t);
            }
        }
    }
    return n;
#else
    int n = 0;
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const int slice = x - lo[0];
        if (ylo[slice] > yhi[slice]) continue;
        const Eigen::Vector3f r = (r0 + float(slice) * s.gx) + float(ylo[slice] - lo[1]) * s.gy;
        float c = r.squaredNorm(), dc = 2.0f * r.dot(s.gy) + gyy, b2 = 2.0f * r.dot(s.gz);
        const unsigned keep = ~unsigned(skipRows >> (x << 3)) & 0xffu;  // bit y: row (x, y) not settled
        // Branch-free: every row is written at n, kept (n advances) when its line meets the
        // ellipsoid and it is not skipped (at most 64 rows, so n < 64 at every write).
        for (int y = ylo[slice]; y <= yhi[slice]; ++y, c += dc, dc += 2.0f * gyy, b2 += db2) {
            rows.offset[n] = std::uint16_t((x << 6) + (y << 3));
            rows.c[n] = c;
            rows.b2[n] = b2;
            const bool meets = !(b2 * b2 <= 4.0f * gzz * (c - 1.0f));
            n += int(meets) & int(keep >> y);
        }
    }
    return n;
#endif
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
inline void addKernelWith(const KernelSetup& s, const IndexBox& box, const openvdb::Coord& origin, double voxel,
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
    KernelRows rows;
    rows.amp = s.amp;
    rows.gzz = s.gzz;
    int ylo[kLeafDim], yhi[kLeafDim];
    sliceRowRanges(s, r0, hi[0] - lo[0] + 1, lo[1], hi[1], ylo, yhi);
    rows.count = gatherKernelRows(s, r0, lo, hi, ylo, yhi, skipRows, rows);
    if (rows.count > 0) Kernels::kernel(rows, buf);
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
    addKernelWith<Kernels>(kernelSetup(s, v), b, o, v, skip, buf);
}

}  // namespace

void addSplatScalar(const Splat& s, const IndexBox& b, const openvdb::Coord& o, double v, std::uint64_t skip,
                    float* buf) {
    addSplatUsing<ScalarKernels>(s, b, o, v, skip, buf);
}

AddKernelFn selectAddKernel(RowCode code) {
    switch (usableRowCode(code)) {
#if defined(ANISO_HAVE_AVX2_ROWS)
    case RowCode::Avx2: return addKernelWith<Avx2Kernels>;
#endif
#if defined(__SSE2__)
    case RowCode::Sse2: return addKernelWith<Sse2Kernels>;
#endif
    default: return addKernelWith<ScalarKernels>;
    }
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
    if (cpuRunsAvx2()) return RowCode::Avx2;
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
