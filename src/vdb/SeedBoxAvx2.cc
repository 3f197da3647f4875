// The seeds of a box in AVX2 (vdb/SeedBox.h): rows of up to 4 voxels along z a batch, every Voronoi region
// of the triangle computed for all 4 and chosen by masks, lowest priority first so that the
// scalar version's first matching region wins; the same double operations in the same order as
// SeedBox.cc's query (this file alone is built with -mavx2 -ffp-contract=off).
#include "vdb/SeedBox.h"

#if !defined(__AVX2__)
#error "SeedBoxAvx2.cc must be compiled with -mavx2"
#endif

#include <immintrin.h>

namespace aniso::seeds {

namespace {

using V = __m256d;

V add(V a, V b) { return _mm256_add_pd(a, b); }
V sub(V a, V b) { return _mm256_sub_pd(a, b); }
V mul(V a, V b) { return _mm256_mul_pd(a, b); }
V div(V a, V b) { return _mm256_div_pd(a, b); }
V le(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_LE_OQ); }
V ge(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_GE_OQ); }
V lt(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_LT_OQ); }
V gt(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
V both(V a, V b) { return _mm256_and_pd(a, b); }
V all3(V a, V b, V c) { return _mm256_and_pd(_mm256_and_pd(a, b), c); }
V pick(V otherwise, V value, V mask) { return _mm256_blendv_pd(otherwise, value, mask); }
V clamp(V d2) { return _mm256_max_pd(d2, _mm256_setzero_pd()); }  // d2 > 0 ? d2 : 0
V broadcast(double x) { return _mm256_set1_pd(x); }
/// u . v as the scalar version sums it: (u0 v0 + u1 v1) + u2 v2.
V dot(V u0, V u1, V u2, V v0, V v1, V v2) { return add(add(mul(u0, v0), mul(u1, v1)), mul(u2, v2)); }

/// The triangle's numbers in every lane.
struct Lanes {
    V a[3], ab[3], ac[3], normal[3], abab, abac, acac;
    explicit Lanes(const PreparedTriangle& t)
        : abab(broadcast(t.abab)), abac(broadcast(t.abac)), acac(broadcast(t.acac)) {
        for (int i = 0; i < 3; ++i) {
            a[i] = broadcast(t.a[i]);
            ab[i] = broadcast(t.ab[i]);
            ac[i] = broadcast(t.ac[i]);
            normal[i] = broadcast(t.normal[i]);
        }
    }
};

/// The voxels offset .. offset + 3 of one row along z, at p = (px, py, pz): those where `valid`
/// (the others get bound 0, so they never change).
void queryRow(const PreparedTriangle& t, const Lanes& l, std::uint32_t triangle, V px, V py, V pz, V valid, int offset,
              SeedLeafBest& best) {
    const V zero = _mm256_setzero_pd(), one = broadcast(1.0), two = broadcast(2.0);
    const V bound = both(valid, _mm256_loadu_pd(best.distanceSquared + offset));
    const V ap0 = sub(px, l.a[0]);
    const V ap1 = sub(py, l.a[1]);
    const V ap2v = sub(pz, l.a[2]);
    const V h = dot(l.normal[0], l.normal[1], l.normal[2], ap0, ap1, ap2v);
    const V hh = mul(h, h);
    const V nearPlane = lt(hh, bound);  // the scalar version's early return where not
    if (_mm256_movemask_pd(nearPlane) == 0) return;
    const V d1 = dot(l.ab[0], l.ab[1], l.ab[2], ap0, ap1, ap2v);
    const V d2 = dot(l.ac[0], l.ac[1], l.ac[2], ap0, ap1, ap2v);
    const V ap2 = dot(ap0, ap1, ap2v, ap0, ap1, ap2v);
    const V d3 = sub(d1, l.abab), d4 = sub(d2, l.abac);
    const V vc = sub(mul(d1, d4), mul(d3, d2));
    const V d5 = sub(d1, l.abac), d6 = sub(d2, l.acac);
    const V vb = sub(mul(d5, d2), mul(d1, d6));
    const V va = sub(mul(d3, d6), mul(d5, d4));

    const V e43 = sub(d4, d3), e56 = sub(d5, d6);
    const V sum = add(add(va, vb), vc);

    // Each region's lanes (a lane may be in several: the scalar version's first wins, so the
    // regions are blended in reverse order below); a region no lane is in is not computed.
    const V inA = both(le(d1, zero), le(d2, zero));
    const V inB = both(ge(d3, zero), le(d4, d3));
    const V inAB = all3(le(vc, zero), ge(d1, zero), le(d3, zero));
    const V inC = both(ge(d6, zero), le(d5, d6));
    const V inAC = all3(le(vb, zero), ge(d2, zero), le(d6, zero));
    const V inBC = all3(le(va, zero), ge(e43, zero), ge(e56, zero));
    const V allLanes = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    const V degenerate = t.hasNormal ? _mm256_cmp_pd(sum, zero, _CMP_NGT_UQ) : allLanes;  // !(sum > 0)
    const V onBoundary = _mm256_or_pd(_mm256_or_pd(_mm256_or_pd(inA, inB), _mm256_or_pd(inAB, inC)),
                                      _mm256_or_pd(inAC, inBC));
    const int boundaryLanes = _mm256_movemask_pd(onBoundary);
    const V interior = _mm256_andnot_pd(_mm256_or_pd(onBoundary, degenerate), allLanes);

    // interior (the last region of the scalar version)
    V dist = hh, v = zero, w = zero;
    if (_mm256_movemask_pd(interior)) {
        v = div(vb, sum);
        w = div(vc, sum);
    }
    // degenerate
    dist = pick(dist, ap2, degenerate);
    v = pick(v, zero, degenerate);
    w = pick(w, zero, degenerate);
    if (boundaryLanes) {
        // edge bc: b + w (c - b)
        if (_mm256_movemask_pd(inBC)) {
            const V bc2 = add(e43, e56);
            const V wBc = both(gt(bc2, zero), div(e43, bc2));
            const V bp2 = add(sub(ap2, mul(two, d1)), l.abab);
            dist = pick(dist, clamp(add(sub(bp2, mul(mul(two, wBc), e43)), mul(mul(wBc, wBc), bc2))), inBC);
            v = pick(v, sub(one, wBc), inBC);
            w = pick(w, wBc, inBC);
        }
        // edge ac
        if (_mm256_movemask_pd(inAC)) {
            const V wAc = t.acac > 0 ? div(d2, l.acac) : zero;
            dist = pick(dist, clamp(add(sub(ap2, mul(mul(two, wAc), d2)), mul(mul(wAc, wAc), l.acac))), inAC);
            v = pick(v, zero, inAC);
            w = pick(w, wAc, inAC);
        }
        // corner c
        if (_mm256_movemask_pd(inC)) {
            dist = pick(dist, clamp(add(sub(ap2, mul(two, d2)), l.acac)), inC);
            v = pick(v, zero, inC);
            w = pick(w, one, inC);
        }
        // edge ab
        if (_mm256_movemask_pd(inAB)) {
            const V vAb = t.abab > 0 ? div(d1, l.abab) : zero;
            dist = pick(dist, clamp(add(sub(ap2, mul(mul(two, vAb), d1)), mul(mul(vAb, vAb), l.abab))), inAB);
            v = pick(v, vAb, inAB);
            w = pick(w, zero, inAB);
        }
        // corner b
        if (_mm256_movemask_pd(inB)) {
            dist = pick(dist, clamp(add(sub(ap2, mul(two, d1)), l.abab)), inB);
            v = pick(v, one, inB);
            w = pick(w, zero, inB);
        }
        // corner a (the first region of the scalar version)
        dist = pick(dist, ap2, inA);
        v = pick(v, zero, inA);
        w = pick(w, zero, inA);
    }

    const V nearerMask = both(nearPlane, lt(dist, bound));
    int nearer = _mm256_movemask_pd(nearerMask);
    if (nearer == 0) return;
    const __m256i store = _mm256_castpd_si256(nearerMask);
    _mm256_maskstore_pd(best.distanceSquared + offset, store, dist);
    _mm256_maskstore_pd(best.v + offset, store, v);
    _mm256_maskstore_pd(best.w + offset, store, w);
    const int inside = _mm256_movemask_pd(interior);
    for (; nearer; nearer &= nearer - 1) {
        const int lane = __builtin_ctz(unsigned(nearer));
        best.interior[offset + lane] = (inside >> lane) & 1;
        best.triangle[offset + lane] = triangle;
    }
}

}  // namespace

void seedBoxAvx2(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best) {
    const Lanes lanes(t);
    const V lane = _mm256_set_pd(3, 2, 1, 0);
    for (int z = box.lo[2]; z <= box.hi[2]; z += 4) {  // rows of up to 4 voxels along z
        const V pz = add(broadcast(box.origin[2]), add(broadcast(z), lane));  // origin + (z + lane), exact
        const V valid = lt(lane, broadcast(box.hi[2] - z + 1));
        for (int x = box.lo[0]; x <= box.hi[0]; ++x) {
            const V px = broadcast(box.origin[0] + x);
            for (int y = box.lo[1]; y <= box.hi[1]; ++y)
                queryRow(t, lanes, triangle, px, broadcast(box.origin[1] + y), pz, valid, (x * kLeafDim + y) * kLeafDim + z,
                         best);
        }
    }
}

}  // namespace aniso::seeds
