// vdb/SeedBox.h's seedBox four voxels at a time in AVX2 (this file alone is compiled with -mavx2
// and -ffp-contract=off; SeedBox.cc calls it only on a processor that has AVX2). Every lane
// computes the scalar query's expressions in the same order, the branches turned into masks:
// the same bits as seedBoxScalar. Plain loops over raw arrays, no templates from elsewhere.
#include "vdb/SeedBox.h"

#include <immintrin.h>

#if !defined(__AVX2__)
#error "SeedBoxAvx2.cc must be compiled with -mavx2"
#endif
#if defined(__FMA__)
#error "SeedBoxAvx2.cc must not be compiled with -mfma (fused multiply-adds change the bits)"
#endif

namespace aniso::seeds {

namespace {

/// The lanes of one query (4 voxels), as the scalar query returns them.
struct Lanes {
    __m256d distanceSquared, v, w, interior;  ///< interior: all ones where true
};

__m256d clamp(__m256d d2) { return _mm256_and_pd(d2, _mm256_cmp_pd(d2, _mm256_setzero_pd(), _CMP_GT_OQ)); }
__m256d le(__m256d a, __m256d b) { return _mm256_cmp_pd(a, b, _CMP_LE_OQ); }
__m256d ge(__m256d a, __m256d b) { return _mm256_cmp_pd(a, b, _CMP_GE_OQ); }
__m256d mul(__m256d a, __m256d b) { return _mm256_mul_pd(a, b); }
__m256d add(__m256d a, __m256d b) { return _mm256_add_pd(a, b); }
__m256d sub(__m256d a, __m256d b) { return _mm256_sub_pd(a, b); }
__m256d both(__m256d a, __m256d b) { return _mm256_and_pd(a, b); }
/// b where mask, else a.
__m256d pick(__m256d a, __m256d b, __m256d mask) { return _mm256_blendv_pd(a, b, mask); }

/// The triangle's numbers broadcast to the lanes.
struct TriangleLanes {
    __m256d n2, ab2, ac2, abab, abac, acac, two, one, zero;
    __m256d ababPositive, acacPositive;  ///< abab > 0, acac > 0 (all ones where true)
    bool hasNormal;
    explicit TriangleLanes(const PreparedTriangle& t)
        : n2(_mm256_set1_pd(t.normal[2])), ab2(_mm256_set1_pd(t.ab[2])), ac2(_mm256_set1_pd(t.ac[2])),
          abab(_mm256_set1_pd(t.abab)), abac(_mm256_set1_pd(t.abac)), acac(_mm256_set1_pd(t.acac)),
          two(_mm256_set1_pd(2.0)), one(_mm256_set1_pd(1.0)), zero(_mm256_setzero_pd()),
          ababPositive(_mm256_cmp_pd(abab, zero, _CMP_GT_OQ)), acacPositive(_mm256_cmp_pd(acac, zero, _CMP_GT_OQ)),
          hasNormal(t.hasNormal) {}
};

/// The scalar query (SeedBox.cc) past the plane's test, for the lanes of `near` (h h < bound):
/// d1, d2, ap2 are the dot products with ap = p - a, h the distance to the plane. Each lane takes
/// the result of the first region whose test holds, as the scalar returns it; a region's result
/// is computed only where some lane takes it (the divisions are slow).
Lanes regions(const TriangleLanes& t, __m256d near, __m256d h, __m256d d1, __m256d d2, __m256d ap2) {
    const __m256d zero = t.zero, one = t.one, two = t.two;
    const __m256d d3 = sub(d1, t.abab), d4 = sub(d2, t.abac);
    const __m256d vc = sub(mul(d1, d4), mul(d3, d2));
    const __m256d d5 = sub(d1, t.abac), d6 = sub(d2, t.acac);
    const __m256d vb = sub(mul(d5, d2), mul(d1, d6));
    const __m256d va = sub(mul(d3, d6), mul(d5, d4));
    const __m256d e43 = sub(d4, d3), e56 = sub(d5, d6);
    // The lanes each region takes: those left by the regions before whose test holds.
    __m256d left = near;
    const auto first = [&left](__m256d test) {
        const __m256d taken = both(left, test);
        left = _mm256_andnot_pd(test, left);
        return taken;
    };
    const __m256d cornerA = first(both(le(d1, zero), le(d2, zero)));
    const __m256d cornerB = first(both(ge(d3, zero), le(d4, d3)));
    const __m256d edgeAB = first(both(le(vc, zero), both(ge(d1, zero), le(d3, zero))));
    const __m256d cornerC = first(both(ge(d6, zero), le(d5, d6)));
    const __m256d edgeAC = first(both(le(vb, zero), both(ge(d2, zero), le(d6, zero))));
    const __m256d edgeBC = first(both(le(va, zero), both(ge(e43, zero), ge(e56, zero))));
    const __m256d sum = add(add(va, vb), vc);
    // interior, unless !(sum > 0) || !hasNormal: then the vertex a's (ap2, 0, 0)
    const __m256d inside = both(left, t.hasNormal ? _mm256_cmp_pd(sum, zero, _CMP_GT_OQ) : zero);
    const auto any = [](__m256d mask) { return _mm256_movemask_pd(mask) != 0; };
    Lanes q{ap2, zero, zero, inside};
    const auto take = [&q](__m256d mask, __m256d d, __m256d v, __m256d w) {
        q.distanceSquared = pick(q.distanceSquared, d, mask);
        q.v = pick(q.v, v, mask);
        q.w = pick(q.w, w, mask);
    };
    if (any(inside)) take(inside, mul(h, h), _mm256_div_pd(vb, sum), _mm256_div_pd(vc, sum));
    if (any(edgeBC)) {  // b + w (c - b)
        const __m256d bc2 = add(e43, e56);
        const __m256d w = pick(zero, _mm256_div_pd(e43, bc2), _mm256_cmp_pd(bc2, zero, _CMP_GT_OQ));
        const __m256d bp2 = add(sub(ap2, mul(two, d1)), t.abab);
        take(edgeBC, clamp(add(sub(bp2, mul(mul(two, w), e43)), mul(mul(w, w), bc2))), sub(one, w), w);
    }
    if (any(edgeAC)) {
        const __m256d w = pick(zero, _mm256_div_pd(d2, t.acac), t.acacPositive);
        take(edgeAC, clamp(add(sub(ap2, mul(mul(two, w), d2)), mul(mul(w, w), t.acac))), zero, w);
    }
    if (any(cornerC)) take(cornerC, clamp(add(sub(ap2, mul(two, d2)), t.acac)), zero, one);
    if (any(edgeAB)) {
        const __m256d v = pick(zero, _mm256_div_pd(d1, t.abab), t.ababPositive);
        take(edgeAB, clamp(add(sub(ap2, mul(mul(two, v), d1)), mul(mul(v, v), t.abab))), v, zero);
    }
    if (any(cornerB)) take(cornerB, clamp(add(sub(ap2, mul(two, d1)), t.abab)), one, zero);
    (void)cornerA;  // corner a: (ap2, 0, 0), as q starts
    return q;
}

/// The lanes of `mask` (bits 0-3) first, in their order: the index vectors of
/// _mm256_permutevar8x32 for each mask (a double is two 32-bit halves). Made by the compiler
/// (constexpr): no code of this file runs before the processor is known to have AVX2.
struct LeftPack {
    alignas(32) int index[16][8];
    constexpr LeftPack() : index{} {
        for (int mask = 0; mask < 16; ++mask) {
            int n = 0;
            for (int lane = 0; lane < 4; ++lane)
                if (mask & (1 << lane)) {
                    index[mask][2 * n] = 2 * lane;
                    index[mask][2 * n + 1] = 2 * lane + 1;
                    ++n;
                }
            for (; n < 4; ++n) index[mask][2 * n] = index[mask][2 * n + 1] = 0;
        }
    }
};
constexpr LeftPack kLeftPack;

}  // namespace

void seedBoxAvx2(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best) {
    const int nz = box.hi[2] - box.lo[2] + 1;
    if (box.hi[0] < box.lo[0] || box.hi[1] < box.lo[1] || nz <= 0) return;
    // 1. The plane's test for every voxel of the box, a row along z in one or two vectors (lanes
    //    z = lo + 0 .. 3, lo + 4 .. 7; those past hi masked off): h h < bound, else the scalar
    //    returns the bound (not nearer). The voxels that pass packed together, with ap (= p - a),
    //    h, the bound and the offset.
    constexpr int kPacked = kLeafVoxels + 4;
    alignas(32) double p0[kPacked], p1[kPacked], pz[kPacked], ph[kPacked], pBound[kPacked];
    alignas(32) long long pOffset[kPacked];
    int packed = 0;
    const int chunks = nz > 4 ? 2 : 1;
    __m256d az[2], n2az[2], valid[2];
    __m256i zLane[2];
    for (int c = 0; c < 2; ++c) {
        const double z0 = box.lo[2] + 4 * c;
        az[c] = sub(add(_mm256_set1_pd(box.origin[2]), add(_mm256_set1_pd(z0), _mm256_set_pd(3, 2, 1, 0))),
                    _mm256_set1_pd(t.a[2]));  // (origin + z) - a: z + lane is exact
        n2az[c] = mul(_mm256_set1_pd(t.normal[2]), az[c]);
        valid[c] = _mm256_castsi256_pd(
            _mm256_cmpgt_epi64(_mm256_set1_epi64x(nz - 4 * c), _mm256_set_epi64x(3, 2, 1, 0)));
        zLane[c] = _mm256_add_epi64(_mm256_set1_epi64x(box.lo[2] + 4 * c), _mm256_set_epi64x(3, 2, 1, 0));
    }
    for (int x = box.lo[0]; x <= box.hi[0]; ++x) {
        const double ap0 = (box.origin[0] + x) - t.a[0];
        const __m256d ap0s = _mm256_set1_pd(ap0);
        for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
            const double ap1 = (box.origin[1] + y) - t.a[1];
            const __m256d ap1s = _mm256_set1_pd(ap1);
            const __m256d rowH = _mm256_set1_pd(t.normal[0] * ap0 + t.normal[1] * ap1);  // RowTerms' h
            const int row = (x * kLeafDim + y) * kLeafDim;
            for (int c = 0; c < chunks; ++c) {
                const int first = row + box.lo[2] + 4 * c;
                const __m256d bound = _mm256_maskload_pd(best.distanceSquared + first, _mm256_castpd_si256(valid[c]));
                const __m256d h = add(rowH, n2az[c]);  // the z term added last, as the scalar adds it
                const int near = _mm256_movemask_pd(both(valid[c], _mm256_cmp_pd(mul(h, h), bound, _CMP_NGE_UQ)));
                // (packed whatever near is, none where 0: a branch here is mispredicted often)
                const __m256i pack = _mm256_load_si256(reinterpret_cast<const __m256i*>(kLeftPack.index[near]));
                const auto put = [&](double* to, __m256d v) {
                    _mm256_storeu_pd(to + packed, _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), pack)));
                };
                put(p0, ap0s);
                put(p1, ap1s);
                put(pz, az[c]);
                put(ph, h);
                put(pBound, bound);
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(pOffset + packed),
                                    _mm256_permutevar8x32_epi32(_mm256_add_epi64(_mm256_set1_epi64x(row), zLane[c]), pack));
                packed += __builtin_popcount(unsigned(near));
            }
        }
    }
    if (packed == 0) return;
    for (int k = packed; k < ((packed + 3) & ~3); ++k) {  // whole lanes past the end: copies, masked off
        p0[k] = p0[0];
        p1[k] = p1[0];
        pz[k] = pz[0];
        ph[k] = ph[0];
        pBound[k] = pBound[0];
        pOffset[k] = pOffset[0];
    }
    // 3. Ericson's regions for the packed voxels, four at a time; kept where nearer.
    const TriangleLanes lanes(t);
    const __m256i laneNumber = _mm256_set_epi64x(3, 2, 1, 0);
    const __m256d ab0 = _mm256_set1_pd(t.ab[0]), ab1 = _mm256_set1_pd(t.ab[1]);
    const __m256d ac0 = _mm256_set1_pd(t.ac[0]), ac1 = _mm256_set1_pd(t.ac[1]);
    for (int k = 0; k < packed; k += 4) {
        const __m256d ap0 = _mm256_load_pd(p0 + k), a1 = _mm256_load_pd(p1 + k), az = _mm256_load_pd(pz + k);
        const __m256d bound = _mm256_load_pd(pBound + k);
        const __m256d valid = _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(packed - k), laneNumber));
        const __m256d d1 = add(add(mul(ab0, ap0), mul(ab1, a1)), mul(lanes.ab2, az));
        const __m256d d2 = add(add(mul(ac0, ap0), mul(ac1, a1)), mul(lanes.ac2, az));
        const __m256d ap2 = add(add(mul(ap0, ap0), mul(a1, a1)), mul(az, az));
        const Lanes q = regions(lanes, valid, _mm256_load_pd(ph + k), d1, d2, ap2);
        const int nearer = _mm256_movemask_pd(both(valid, _mm256_cmp_pd(q.distanceSquared, bound, _CMP_LT_OQ)));
        if (nearer == 0) continue;
        alignas(32) double d[4], v[4], w[4];
        _mm256_store_pd(d, q.distanceSquared);
        _mm256_store_pd(v, q.v);
        _mm256_store_pd(w, q.w);
        const int interior = _mm256_movemask_pd(q.interior);
        for (int lanes = nearer; lanes != 0; lanes &= lanes - 1) {
            const int lane = __builtin_ctz(unsigned(lanes));
            const auto o = pOffset[k + lane];
            best.distanceSquared[o] = d[lane];
            best.v[o] = v[lane];
            best.w[o] = w[lane];
            best.interior[o] = (interior & (1 << lane)) != 0;
            best.triangle[o] = triangle;
        }
    }
}

}  // namespace aniso::seeds
