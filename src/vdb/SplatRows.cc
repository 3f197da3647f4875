#include "vdb/SplatRows.h"

#include "core/CpuFeatures.h"
#include "vdb/SplatRowKernels.h"

#include <algorithm>
#include <cmath>

namespace aniso {
namespace raster {

namespace {

/// The row kernels as the setup below calls them: inlined for scalar and SSE2, through the AVX2
/// TU (SplatRowsAvx2.cc, one call per splat and leaf) for AVX2. Scalar and SSE2: the setup
/// gathers a splat's rows first (KernelRows, SphereRows), the kernel adds them all; AVX2 (fused):
/// the setup hands over the slices (KernelSlices), whose rows are made and added in one loop.
/// Timings in bench/profile.md.
struct ScalarKernels {
    static constexpr bool fused = false;  // the rows gathered first, then added
    static void kernel(const KernelRows& r, float* buf) { addKernelRowsWith<RowScalar>(r, buf); }
    static void sphere(const SphereRows& r, float* buf) { addSphereRowsWith<RowScalar>(r, buf); }
};
#if defined(__SSE2__)
struct Sse2Kernels {
    static constexpr bool fused = false;
    static void kernel(const KernelRows& r, float* buf) { addKernelRowsWith<RowSse2>(r, buf); }
    static void sphere(const SphereRows& r, float* buf) { addSphereRowsWith<RowSse2>(r, buf); }
};
#endif
#if defined(ANISO_HAVE_AVX2_ROWS)
struct Avx2Kernels {
    static constexpr bool fused = true;  // the slices' rows made and added in one loop
    static void slices(const KernelSlices& k, float* buf) { addKernelSlicesAvx2(k, buf); }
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

/// Each slice's first row r = r0 + slice gx + (ylo - lo[1]) gy: c = |r|^2, dc = 2 r.gy + |gy|^2,
/// b2 = 2 r.gz (slices 0 .. slices - 1; the others unset), with Eigen's order of the sums of
/// Vector3f (a0 + (a1 + a2)), so the floats are those of the Eigen expressions. SSE2: 4 slices
/// an instruction (the per-slice setup costs more than a slice's rows).
inline void sliceFirstRows(const KernelSetup& s, const Eigen::Vector3f& r0, int slices, int yLeafLo, const int* ylo,
                           float* c, float* dc, float* b2) {
#if defined(__SSE2__)
    const __m128 two = _mm_set1_ps(2.0f), gyy = _mm_set1_ps(s.gyy);
    for (int h = 0; h < slices; h += 4) {
        const __m128 X = _mm_setr_ps(float(h), float(h + 1), float(h + 2), float(h + 3));
        const __m128 Y = _mm_setr_ps(float(ylo[h] - yLeafLo), float(ylo[h + 1] - yLeafLo), float(ylo[h + 2] - yLeafLo),
                                     float(ylo[h + 3] - yLeafLo));
        __m128 r[3];
        for (int i = 0; i < 3; ++i)
            r[i] = _mm_add_ps(_mm_add_ps(_mm_set1_ps(r0[i]), _mm_mul_ps(X, _mm_set1_ps(s.gx[i]))),
                              _mm_mul_ps(Y, _mm_set1_ps(s.gy[i])));
        auto dot = [&](const __m128* a, const __m128* b) {
            return _mm_add_ps(_mm_mul_ps(a[0], b[0]), _mm_add_ps(_mm_mul_ps(a[1], b[1]), _mm_mul_ps(a[2], b[2])));
        };
        const __m128 gy[3] = {_mm_set1_ps(s.gy[0]), _mm_set1_ps(s.gy[1]), _mm_set1_ps(s.gy[2])};
        const __m128 gz[3] = {_mm_set1_ps(s.gz[0]), _mm_set1_ps(s.gz[1]), _mm_set1_ps(s.gz[2])};
        _mm_storeu_ps(c + h, dot(r, r));
        _mm_storeu_ps(dc + h, _mm_add_ps(_mm_mul_ps(two, dot(r, gy)), gyy));
        _mm_storeu_ps(b2 + h, _mm_mul_ps(two, dot(r, gz)));
    }
#else
    for (int slice = 0; slice < slices; ++slice) {
        const Eigen::Vector3f r = (r0 + float(slice) * s.gx) + float(ylo[slice] - yLeafLo) * s.gy;
        c[slice] = r.squaredNorm(), dc[slice] = 2.0f * r.dot(s.gy) + s.gyy, b2[slice] = 2.0f * r.dot(s.gz);
    }
#endif
}

/// The rows of slices x = lo[0] .. hi[0] (leaf-relative) from their ranges [ylo, yhi] (indexed
/// x - lo[0]), gathered into `rows` (c = |r_xy|^2, b2 = 2 r_xy.g_z at z = 0): those whose line
/// meets the ellipsoid (b2^2 > 4 gzz (c - 1)) and whose bit 8 x + y of `skipRows` is clear.
/// Returns the number of rows.
inline int gatherKernelRows(const KernelSetup& s, const Eigen::Vector3f& r0, const int (&lo)[2], const int (&hi)[2],
                            const int* ylo, const int* yhi, std::uint64_t skipRows, KernelRows& rows) {
    const float gzz = s.gzz, gyy = s.gyy, db2 = s.db2;
    alignas(16) float c0[kLeafDim], dc0[kLeafDim], b20[kLeafDim];
    sliceFirstRows(s, r0, hi[0] - lo[0] + 1, lo[1], ylo, c0, dc0, b20);
    int n = 0;
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const int slice = x - lo[0];
        if (ylo[slice] > yhi[slice]) continue;
        // Along y, by differences: c(y + 1) = c(y) + dc, dc += 2 |gy|^2; b2(y + 1) = b2(y) + 2 gy.gz.
        float c = c0[slice], dc = dc0[slice], b2 = b20[slice];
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
}

/// The slices x = lo[0] .. hi[0] (leaf-relative) with rows in their ranges [ylo, yhi] (indexed
/// x - lo[0]) and their first rows' values, for Kernels::slices (every row of a range is added:
/// those that miss the ellipsoid add +0). Returns the number of slices.
inline int gatherKernelSlices(const KernelSetup& s, const Eigen::Vector3f& r0, const int (&lo)[2], const int (&hi)[2],
                              const int* ylo, const int* yhi, std::uint64_t skipRows, KernelSlices& slices) {
    alignas(16) float c0[kLeafDim], dc0[kLeafDim], b20[kLeafDim];
    sliceFirstRows(s, r0, hi[0] - lo[0] + 1, lo[1], ylo, c0, dc0, b20);
    slices.gzz = s.gzz, slices.amp = s.amp, slices.twoGyy = 2.0f * s.gyy, slices.db2 = s.db2;
    int n = 0;
    for (int x = lo[0]; x <= hi[0]; ++x) {
        const int slice = x - lo[0];
        slices.x[n] = std::uint8_t(x), slices.ylo[n] = std::uint8_t(ylo[slice]), slices.yhi[n] = std::uint8_t(yhi[slice]);
        slices.keep[n] = std::uint8_t(~unsigned(skipRows >> (x << 3)) & 0xffu);  // bit y: row (x, y) not settled
        slices.c[n] = c0[slice], slices.dc[n] = dc0[slice], slices.b2[n] = b20[slice];
        n += int(ylo[slice] <= yhi[slice] && slices.keep[n] != 0);
    }
    return n;
}

/// Adds one kernel splat to a leaf buffer (offset = 64 x + 8 y + z, the LeafNode layout).
///
/// Rows along z are evaluated whole: for a row (x, y) that meets the ellipsoid, all 8 voxels at
/// once by Kernels::kernel (vdb/SplatRowKernels.h; every version the same arithmetic):
///   r(z) = r_xy + z g_z,  q^2(z) = |r_xy|^2 + z (2 r_xy.g_z + z |g_z|^2),
///   value(z) = amplitude P(sqrt(q^2)) where q^2 < 1.
/// Only the rows' range per x slice is found analytically (the ellipse of the slice,
/// sliceRowRanges); the rows are gathered first (gatherKernelRows), then added in one call. The
/// per-splat numbers come from the splat's KernelSetup, made once for all its leaves.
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
    int ylo[kLeafDim] = {}, yhi[kLeafDim] = {};  // zero past the slices: read, unused, by sliceFirstRows
    sliceRowRanges(s, r0, hi[0] - lo[0] + 1, lo[1], hi[1], ylo, yhi);
    if constexpr (Kernels::fused) {
        KernelSlices slices;
        slices.count = gatherKernelSlices(s, r0, lo, hi, ylo, yhi, skipRows, slices);
        if (slices.count > 0) Kernels::slices(slices, buf);
    } else {
        KernelRows rows;
        rows.amp = s.amp;
        rows.gzz = s.gzz;
        rows.count = gatherKernelRows(s, r0, lo, hi, ylo, yhi, skipRows, rows);
        if (rows.count > 0) Kernels::kernel(rows, buf);
    }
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

namespace {
/// pick(Kernels{}) for the row kernels that usableRowCode(code) names.
template <class Pick>
auto withKernels(RowCode code, Pick pick) {
    switch (usableRowCode(code)) {
#if defined(ANISO_HAVE_AVX2_ROWS)
    case RowCode::Avx2: return pick(Avx2Kernels{});
#endif
#if defined(__SSE2__)
    case RowCode::Sse2: return pick(Sse2Kernels{});
#endif
    default: return pick(ScalarKernels{});
    }
}
}  // namespace

AddKernelFn selectAddKernel(RowCode code) {
    return withKernels(code, [](auto k) -> AddKernelFn { return addKernelWith<decltype(k)>; });
}

AddSplatFn selectAddSplat(RowCode code) {
    return withKernels(code, [](auto k) -> AddSplatFn { return addSplatUsing<decltype(k)>; });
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
