// One particle's Shepard weights on one row of 8 nodes of the velocity lattice (vdb/VelocityField):
// for the nodes z = 0..7 of the row whose bit is set and that lie within h of the particle,
//   W[z] += P(d / h),   S*[z] += P(d / h) v*,    d^2 = dxy2 + (z - uz)^2     (node units)
// with P the cubic spline (core/CubicSpline.h), and the same for the rows (x, y) of a leaf of
// 8^3 nodes (addShepardParticle), dxy2 = (x - ux)^2 + (y - uy)^2. Three versions of the same
// arithmetic, bit for bit the scalar splineShape(std::sqrt(d2) / hn) (no fused multiply-add):
// scalar (any target), SSE2 (every x86-64: two nodes at once, branch-free) and AVX2 (four nodes
// at once, ShepardRowAvx2.cc, chosen at run time). tests/vdb/test_ShepardRow.cc compares them.
#pragma once

#include "core/CubicSpline.h"

#include <cmath>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace aniso::velocity {

/// The row's sums, one array of 8 per quantity (16-byte aligned): W dimensionless, S world units / s.
struct RowSums {
    double* w;
    double* s[3];
};

/// A particle seen from a row: its offset along the row uz and the squared distance dxy2 of the
/// row's line, in node spacings; hn = h in node spacings (hn2 = hn * hn); invHn = 1 / hn is used
/// (a multiplication instead of the division) only when `exactInverse` (hn a power of two: the
/// same bits). `row` has bit z set for the nodes to visit.
struct RowParticle {
    double uz, dxy2, hn, hn2, invHn;
    bool exactInverse;
    const double* v;  ///< 3 components, world units / s
};

/// The scalar version: the reference.
inline void addShepardRowScalar(const RowParticle& p, unsigned row, RowSums out) {
    for (; row; row &= row - 1u) {
        const int z = __builtin_ctz(row);
        const double d2 = p.dxy2 + (z - p.uz) * (z - p.uz);
        if (!(d2 < p.hn2)) continue;
        const double r = std::sqrt(d2), w = splineShape(p.exactInverse ? r * p.invHn : r / p.hn);
        out.w[z] += w;
        for (int a = 0; a < 3; ++a) out.s[a][z] += w * p.v[a];
    }
}

#if defined(__SSE2__)
/// SSE2: nodes (2k, 2k + 1) at once. Lanes outside `row` or h add +0 (sums are never -0: they
/// start at +0 and add products of w >= 0), so every sum gets the same bits as the scalar's.
inline void addShepardRowSse2(const RowParticle& p, unsigned row, RowSums out) {
    const __m128d dxy2 = _mm_set1_pd(p.dxy2), uz = _mm_set1_pd(p.uz), hn2 = _mm_set1_pd(p.hn2);
    const __m128d one = _mm_set1_pd(1.0), half = _mm_set1_pd(0.5), six = _mm_set1_pd(6.0), two = _mm_set1_pd(2.0);
    const __m128d v[3] = {_mm_set1_pd(p.v[0]), _mm_set1_pd(p.v[1]), _mm_set1_pd(p.v[2])};
    for (int z = 0; z < 8; z += 2) {
        const unsigned bits = (row >> z) & 3u;
        if (!bits) continue;
        const __m128d dz = _mm_sub_pd(_mm_setr_pd(double(z), double(z + 1)), uz);
        const __m128d d2 = _mm_add_pd(dxy2, _mm_mul_pd(dz, dz));
        const __m128d lanes = _mm_castsi128_pd(_mm_set_epi64x((bits & 2u) ? -1 : 0, (bits & 1u) ? -1 : 0));
        const __m128d in = _mm_and_pd(lanes, _mm_cmplt_pd(d2, hn2));
        if (!_mm_movemask_pd(in)) continue;
        const __m128d r = _mm_sqrt_pd(d2);
        const __m128d q = p.exactInverse ? _mm_mul_pd(r, _mm_set1_pd(p.invHn)) : _mm_div_pd(r, _mm_set1_pd(p.hn));
        const __m128d a = _mm_sub_pd(one, q);  // d < h: q <= 1 (sqrt(hn * hn) = hn), so P = 0 needs no lane of its own
        const __m128d inner = _mm_sub_pd(one, _mm_mul_pd(_mm_mul_pd(_mm_mul_pd(six, q), q), a));
        const __m128d outer = _mm_mul_pd(_mm_mul_pd(_mm_mul_pd(two, a), a), a);
        const __m128d near = _mm_cmplt_pd(q, half);
        const __m128d w = _mm_and_pd(in, _mm_or_pd(_mm_and_pd(near, inner), _mm_andnot_pd(near, outer)));
        _mm_store_pd(out.w + z, _mm_add_pd(_mm_load_pd(out.w + z), w));
        for (int k = 0; k < 3; ++k)
            _mm_store_pd(out.s[k] + z, _mm_add_pd(_mm_load_pd(out.s[k] + z), _mm_and_pd(in, _mm_mul_pd(w, v[k]))));
    }
}
#endif

/// The fastest version on this target.
inline void addShepardRow(const RowParticle& p, unsigned row, RowSums out) {
#if defined(__SSE2__)
    addShepardRowSse2(p, row, out);
#else
    addShepardRowScalar(p, row, out);
#endif
}

/// One particle seen from a leaf of 8^3 nodes: its position u relative to the leaf's first node
/// (node spacings), the rows x in [lo[0], hi[0]], y in [lo[1], hi[1]] and the nodes z of zRange
/// (bit z) to visit; hn, hn2, invHn, exactInverse, v as in RowParticle.
struct LeafParticle {
    double u[3];
    int lo[2], hi[2];
    unsigned zRange;
    double hn, hn2, invHn;
    bool exactInverse;
    const double* v;  ///< 3 components, world units / s
};

/// A leaf's sums, node 64 x + 8 y + z of each array of 512 (32-byte aligned).
struct LeafSums {
    double* w;
    double* s[3];
};

/// Calls addRow(dxy2, bits, first) for every row (x, y) of `p` that has active nodes (bits: bit z
/// of the 8-bit byte y of words[x], within zRange) and a line within h of the particle; first =
/// 64 x + 8 y, the row's first node.
template <class AddRow>
inline void forEachShepardRow(const LeafParticle& p, const std::uint64_t* words, AddRow&& addRow) {
    for (int x = p.lo[0]; x <= p.hi[0]; ++x) {
        const double dx2 = (x - p.u[0]) * (x - p.u[0]);
        if (!words[x] || !(dx2 < p.hn2)) continue;
        for (int y = p.lo[1]; y <= p.hi[1]; ++y) {
            const unsigned bits = unsigned(words[x] >> (8 * y)) & 0xffu & p.zRange;  // the row's own test (d < h) is exact
            const double dxy2 = dx2 + (y - p.u[1]) * (y - p.u[1]);
            if (!bits || !(dxy2 < p.hn2)) continue;
            addRow(dxy2, bits, 64 * x + 8 * y);
        }
    }
}

/// The particle's kernels on the active nodes of a leaf (words[x]: bit 8 y + z for node (x, y, z)),
/// row by row with addShepardRow.
inline void addShepardParticle(const LeafParticle& p, const std::uint64_t* words, LeafSums out) {
    RowParticle row{p.u[2], 0, p.hn, p.hn2, p.invHn, p.exactInverse, p.v};
    forEachShepardRow(p, words, [&](double dxy2, unsigned bits, int n) {
        row.dxy2 = dxy2;
        addShepardRow(row, bits, RowSums{out.w + n, {out.s[0] + n, out.s[1] + n, out.s[2] + n}});
    });
}

/// The same with addShepardRowScalar: the reference.
inline void addShepardParticleScalar(const LeafParticle& p, const std::uint64_t* words, LeafSums out) {
    RowParticle row{p.u[2], 0, p.hn, p.hn2, p.invHn, p.exactInverse, p.v};
    forEachShepardRow(p, words, [&](double dxy2, unsigned bits, int n) {
        row.dxy2 = dxy2;
        addShepardRowScalar(row, bits, RowSums{out.w + n, {out.s[0] + n, out.s[1] + n, out.s[2] + n}});
    });
}

/// The same in AVX2, four nodes at once (ShepardRowAvx2.cc, built where ANISO_HAVE_AVX2_SHEPARD
/// is defined; call it only when cpuRunsAvx2()).
void addShepardParticleAvx2(const LeafParticle& p, const std::uint64_t* words, LeafSums out);

/// True when 1 / x is exact (x a power of two): r * (1 / x) == r / x for every r.
inline bool hasExactInverse(double x) {
    int e = 0;
    return std::isfinite(x) && x > 0 && std::frexp(x, &e) == 0.5;
}

}  // namespace aniso::velocity
