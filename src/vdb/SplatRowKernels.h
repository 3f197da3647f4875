// The row kernels of the rasteriser (vdb/SplatRows.h): one splat's rows of 8 voxels along z in
// one 8^3-voxel leaf buffer, evaluated for several instruction sets with the same arithmetic in
// the same order (no fused multiply-add: these TUs are built with -ffp-contract=off), so every
// version gives the same bits: scalar (any target), SSE2 (every x86-64: 4 voxels an
// instruction), AVX2 (8: one row an instruction; SplatRowsAvx2.cc, chosen at run time).
//
// Included by SplatRows.cc and SplatRowsAvx2.cc (built with -mavx2). Like surface/SumsKernel.h
// it holds plain types and intrinsics only, its functions in an anonymous namespace: no inline
// function of another library (Eigen, OpenVDB) is compiled with AVX2 and shared with the
// other TU by the linker.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace aniso::raster {

constexpr int kRowsPerLeaf = 64;  ///< 8 x 8 rows of 8 voxels

/// The rows of one kernel splat in one leaf, found by the splat's setup (SplatRows.cc): row k
/// starts at buf[offset[k]] (offset = 64 x + 8 y) and holds, at voxel z = 0..7,
///   q^2(z) = c[k] + z (b2[k] + z gzz),   value(z) = amp P(sqrt(q^2)) where q^2 < 1, else 0,
/// P the cubic spline of the kernel (1 - 6 q^2 (1 - q) below q = 1/2, 2 (1 - q)^3 above).
struct KernelRows {
    float gzz = 0, amp = 0;
    int count = 0;
    std::uint16_t offset[kRowsPerLeaf];
    float c[kRowsPerLeaf], b2[kRowsPerLeaf];
};

/// The slices of one kernel splat in one leaf, for the fused AVX2 path (SplatRowsAvx2.cc): slice k
/// holds the rows y = ylo[k] .. yhi[k] of x = x[k], the first at buf[64 x + 8 ylo] with c, dc, b2
/// (KernelRows' c and b2 of that row, dc = c(y + 1) - c(y)); along y, by the same float steps as
/// the gather of SplatRows.cc: c += dc, dc += twoGyy, b2 += db2. Rows whose bit y of keep[k] is
/// clear (settled) are left alone; a row that misses the ellipsoid adds +0 to every voxel.
struct KernelSlices {
    float gzz = 0, amp = 0, twoGyy = 0, db2 = 0;
    int count = 0;
    std::uint8_t x[8], ylo[8], yhi[8], keep[8];
    float c[8], dc[8], b2[8];
};

/// The rows of one constant splat (a sphere) in one leaf: row k starts at buf[offset[k]] and gets
/// amp at voxel z = 0..7 where (z - cz)^2 < dz2[k] (voxel units relative to the leaf origin).
struct SphereRows {
    float cz = 0, amp = 0;
    int count = 0;
    std::uint16_t offset[kRowsPerLeaf];
    float dz2[kRowsPerLeaf];
};

/// The AVX2 versions (SplatRowsAvx2.cc): call only on a processor with AVX2.
void addSphereRowsAvx2(const SphereRows& rows, float* buf);
void addKernelSlicesAvx2(const KernelSlices& slices, float* buf);

namespace {

/// One voxel at a time (any target): the reference the SIMD versions repeat lane by lane.
struct RowScalar {
    static void add(float* row, float c, float b2, float gzz, float amp) {
        for (int z = 0; z < 8; ++z) {
            const float fz = float(z), q2 = c + fz * (b2 + fz * gzz);
            if (!(q2 < 1.0f)) continue;
            const float q = std::sqrt(std::max(q2, 0.0f)), t = 1.0f - q;
            row[z] += amp * (q < 0.5f ? 1.0f - 6.0f * (q2 * t) : 2.0f * (t * (t * t)));
        }
    }
    static void addSphere(float* row, float cz, float dz2, float amp) {
        for (int z = 0; z < 8; ++z) {
            const float t = float(z) - cz;
            if (t * t < dz2) row[z] += amp;
        }
    }
};

#if defined(__SSE2__)
/// Two halves of 4 voxels, branch-free (outside voxels add +0: the same sum).
struct RowSse2 {
    static void add(float* row, float c, float b2, float gzz, float amp) {
        const __m128 vc = _mm_set1_ps(c), vb = _mm_set1_ps(b2), vg = _mm_set1_ps(gzz), va = _mm_set1_ps(amp);
        const __m128 one = _mm_set1_ps(1.0f);
        for (int h = 0; h < 8; h += 4) {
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
        for (int h = 0; h < 8; h += 4) {
            const __m128 t = _mm_sub_ps(_mm_setr_ps(float(h), float(h + 1), float(h + 2), float(h + 3)), vc);
            const __m128 add = _mm_and_ps(_mm_cmplt_ps(_mm_mul_ps(t, t), vd), va);
            _mm_storeu_ps(row + h, _mm_add_ps(_mm_loadu_ps(row + h), add));
        }
    }
};
#endif

#if defined(__AVX2__)
/// The whole row of 8 voxels at once: RowSse2's operations on 8 lanes (compares ordered and
/// quiet, as cmpltps: false for NaN).
struct RowAvx2 {
    static void add(float* row, float c, float b2, float gzz, float amp) {
        const __m256 z = _mm256_setr_ps(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f);
        addWith(row, c, b2, _mm256_mul_ps(z, _mm256_set1_ps(gzz)), amp);
    }
    /// add() with z gzz (z = 0 .. 7) made once for a splat's rows: the same operations.
    static void addWith(float* row, float c, float b2, __m256 zgzz, float amp) {
        const __m256 one = _mm256_set1_ps(1.0f);
        const __m256 z = _mm256_setr_ps(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f);
        const __m256 q2 = _mm256_add_ps(_mm256_set1_ps(c), _mm256_mul_ps(z, _mm256_add_ps(_mm256_set1_ps(b2), zgzz)));
        const __m256 inside = _mm256_cmp_ps(q2, one, _CMP_LT_OQ);
        const __m256 q = _mm256_sqrt_ps(_mm256_max_ps(q2, _mm256_setzero_ps()));
        const __m256 t = _mm256_sub_ps(one, q);
        const __m256 inner = _mm256_sub_ps(one, _mm256_mul_ps(_mm256_set1_ps(6.0f), _mm256_mul_ps(q2, t)));
        const __m256 outer = _mm256_mul_ps(_mm256_set1_ps(2.0f), _mm256_mul_ps(t, _mm256_mul_ps(t, t)));
        const __m256 near = _mm256_cmp_ps(q, _mm256_set1_ps(0.5f), _CMP_LT_OQ);
        const __m256 p = _mm256_blendv_ps(outer, inner, near);
        const __m256 add = _mm256_and_ps(inside, _mm256_mul_ps(_mm256_set1_ps(amp), p));
        _mm256_storeu_ps(row, _mm256_add_ps(_mm256_loadu_ps(row), add));
    }
    static void addSphere(float* row, float cz, float dz2, float amp) {
        const __m256 t = _mm256_sub_ps(_mm256_setr_ps(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f), _mm256_set1_ps(cz));
        const __m256 add = _mm256_and_ps(_mm256_cmp_ps(_mm256_mul_ps(t, t), _mm256_set1_ps(dz2), _CMP_LT_OQ),
                                         _mm256_set1_ps(amp));
        _mm256_storeu_ps(row, _mm256_add_ps(_mm256_loadu_ps(row), add));
    }
};
#endif

/// Every row of `rows`, in order, with Row's arithmetic.
template <class Row>
inline void addKernelRowsWith(const KernelRows& rows, float* buf) {
    for (int k = 0; k < rows.count; ++k) Row::add(buf + rows.offset[k], rows.c[k], rows.b2[k], rows.gzz, rows.amp);
}
/// Every row of every slice of `slices`, in order (x, then y), with Row's arithmetic: the gather's
/// recurrence and the rows in one loop (no stores and reloads of the rows' c and b2).
template <class Row>
inline void addKernelSlicesWith(const KernelSlices& slices, float* buf) {
    const float gzz = slices.gzz, amp = slices.amp, twoGyy = slices.twoGyy, db2 = slices.db2;
    const int count = slices.count;
#if defined(__AVX2__)
    const __m256 zgzz = _mm256_mul_ps(_mm256_setr_ps(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f), _mm256_set1_ps(gzz));
#endif
    for (int k = 0; k < count; ++k) {
        float c = slices.c[k], dc = slices.dc[k], b2 = slices.b2[k];
        const unsigned keep = slices.keep[k];
        const int ylo = slices.ylo[k], yhi = slices.yhi[k];
        float* row = buf + (int(slices.x[k]) << 6);
        for (int y = ylo; y <= yhi; ++y, c += dc, dc += twoGyy, b2 += db2) {
            if (!((keep >> y) & 1u)) continue;
#if defined(__AVX2__)
            if constexpr (std::is_same_v<Row, RowAvx2>) {
                Row::addWith(row + (y << 3), c, b2, zgzz, amp);
                continue;
            }
#endif
            Row::add(row + (y << 3), c, b2, gzz, amp);
        }
    }
}
template <class Row>
inline void addSphereRowsWith(const SphereRows& rows, float* buf) {
    for (int k = 0; k < rows.count; ++k) Row::addSphere(buf + rows.offset[k], rows.cz, rows.dz2[k], rows.amp);
}

}  // namespace

}  // namespace aniso::raster
