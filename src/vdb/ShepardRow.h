// One particle's Shepard weights on one row of 8 nodes of the velocity lattice (vdb/VelocityField):
// for the nodes z = 0..7 of the row whose bit is set and that lie within h of the particle,
//   W[z] += P(d / h),   S*[z] += P(d / h) v*,    d^2 = dxy2 + (z - uz)^2     (node units)
// with P the cubic spline (core/CubicSpline.h). Two versions of the same arithmetic, bit for bit
// the scalar splineShape(std::sqrt(d2) / hn) (no fused multiply-add): scalar (any target) and SSE2
// (every x86-64: two nodes at once, branch-free). tests/vdb/test_ShepardRow.cc compares them.
#pragma once

#include "core/CubicSpline.h"

#include <cmath>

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

/// True when 1 / x is exact (x a power of two): r * (1 / x) == r / x for every r.
inline bool hasExactInverse(double x) {
    int e = 0;
    return std::isfinite(x) && x > 0 && std::frexp(x, &e) == 0.5;
}

}  // namespace aniso::velocity
