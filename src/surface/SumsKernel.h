// The inner loops of surface/NeighbourSums.h, written once on packs of 4 doubles and compiled
// for several instruction sets: SSE2 (two 128-bit halves; every x86-64), AVX2 (one 256-bit
// register; NeighbourSumsAvx2.cc, chosen at run time) and plain scalar code elsewhere. Every pack
// operation is a correctly rounded IEEE operation on 4 independent lanes, hit t goes to lane
// t % 4 and the lanes are added as (0 + 1) + (2 + 3), so all three give the same bits.
//
// Included by one source file per instruction set: it holds only templates and internal
// (anonymous-namespace) functions of intrinsics and plain types, so code compiled for AVX2 is
// never shared with the other files through the linker.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace aniso::sums {

/// Inputs of one particle's sums (see CellCandidates in NeighbourSums.h).
struct Input {
    const float* u[3];        ///< prefilter coordinates (x - x_ref) / R of the candidates
    std::size_t padded;       ///< candidates, padded to a multiple of 8 with far points
    const double* point;      ///< x, y, z, volume per candidate, then the sentinel's
    std::uint32_t sentinel;   ///< index of the sentinel point: farther than R from the cell
    std::uint32_t* hit;       ///< scratch: padded + 8 entries
    std::uint32_t* hitH;      ///< scratch: padded + 8 entries
    double xi[3];             ///< the particle
    float ui[3];              ///< its prefilter coordinates
    double limitL, limitH, invL, invH;  ///< SumRadii
};

/// The sums of NeighbourSums, as plain numbers.
struct Output {
    double w, wy[3], wyy[6], colour;  ///< wyy: xx, xy, xz, yy, yz, zz
    std::int64_t inL, inH;
};

constexpr float kPrefilter = 1.0f + 1e-4f;  ///< bound on |u_j - u_i|^2 (units of R^2)

namespace {

/// Set bits of a 4-bit mask, and the positions of the set bits packed to the front.
struct Compaction {
    std::uint32_t index[16][4] = {};
    std::uint32_t count[16] = {};
    constexpr Compaction() {
        for (int m = 0; m < 16; ++m)
            for (std::uint32_t b = 0; b < 4; ++b)
                if (m & (1 << b)) index[m][count[m]++] = b;
    }
};
constexpr Compaction kCompaction;

/// Writes the candidates k with |u_k - u_i|^2 < kPrefilter to in.hit, in order; returns how many.
inline std::size_t prefilter(const Input& in) {
    std::uint32_t* hit = in.hit;
    std::size_t n = 0;
#if defined(__AVX2__)
    const __m256 ux = _mm256_set1_ps(in.ui[0]), uy = _mm256_set1_ps(in.ui[1]), uz = _mm256_set1_ps(in.ui[2]);
    const __m256 bound = _mm256_set1_ps(kPrefilter);
    for (std::size_t k = 0; k < in.padded; k += 8) {
        const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(in.u[0] + k), ux);
        const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(in.u[1] + k), uy);
        const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(in.u[2] + k), uz);
        const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
        const int m = _mm256_movemask_ps(_mm256_cmp_ps(d2, bound, _CMP_LT_OQ));
        for (int half = 0; half < 2; ++half) {
            const int h = (m >> (4 * half)) & 15;
            const __m128i slots = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kCompaction.index[h]));
            _mm_storeu_si128(reinterpret_cast<__m128i*>(hit + n), _mm_add_epi32(slots, _mm_set1_epi32(int(k) + 4 * half)));
            n += kCompaction.count[h];
        }
    }
#elif defined(__SSE2__)
    const __m128 ux = _mm_set1_ps(in.ui[0]), uy = _mm_set1_ps(in.ui[1]), uz = _mm_set1_ps(in.ui[2]);
    const __m128 bound = _mm_set1_ps(kPrefilter);
    for (std::size_t k = 0; k < in.padded; k += 4) {
        const __m128 dx = _mm_sub_ps(_mm_loadu_ps(in.u[0] + k), ux);
        const __m128 dy = _mm_sub_ps(_mm_loadu_ps(in.u[1] + k), uy);
        const __m128 dz = _mm_sub_ps(_mm_loadu_ps(in.u[2] + k), uz);
        const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
        const int m = _mm_movemask_ps(_mm_cmplt_ps(d2, bound));
        const __m128i slots = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kCompaction.index[m]));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(hit + n), _mm_add_epi32(slots, _mm_set1_epi32(int(k))));
        n += kCompaction.count[m];
    }
#else
    for (std::size_t k = 0; k < in.padded; ++k) {
        const float dx = in.u[0][k] - in.ui[0], dy = in.u[1][k] - in.ui[1], dz = in.u[2][k] - in.ui[2];
        hit[n] = std::uint32_t(k);
        n += (dx * dx + dy * dy) + dz * dz < kPrefilter;
    }
#endif
    return n;
}

/// splineShape(q) on a pack (q >= 0): both pieces, then a select; the same arithmetic as
/// CubicSpline.h, bit for bit.
template <class P>
inline P splineShape4(P q) {
    const P one = P::set1(1.0);
    const P b = one - q;
    const P inner = one - ((P::set1(6.0) * q) * q) * b;
    const P a = max(b, P::zero());
    const P outer = ((P::set1(2.0) * a) * a) * a;
    const P isInner = lessThan(q, P::set1(0.5));
    return select(isInner, inner, outer);
}

/// (lane 0 + lane 1) + (lane 2 + lane 3).
template <class P>
inline double addLanes(const P& p) {
    double v[4];
    p.store(v);
    return (v[0] + v[1]) + (v[2] + v[3]);
}

template <class P>
inline void load4(const Input& in, const std::uint32_t* idx, P& x, P& y, P& z, P& v) {
    P::transpose(in.point + 4 * std::size_t(idx[0]), in.point + 4 * std::size_t(idx[1]),
                 in.point + 4 * std::size_t(idx[2]), in.point + 4 * std::size_t(idx[3]), x, y, z, v);
}

/// The sums of one particle (NeighbourSums.h): prefilter, then the exact tests and the sums over
/// d < l four hits at a time, compacting the hits with d < h for the colour loop.
template <class P>
Output sumKernel(const Input& in) {
    std::size_t n = prefilter(in);
    while (n % 4) in.hit[n++] = in.sentinel;  // adds 0 to every sum
    const P x0 = P::set1(in.xi[0]), x1 = P::set1(in.xi[1]), x2 = P::set1(in.xi[2]);
    const P limitL = P::set1(in.limitL), limitH = P::set1(in.limitH);
    const P invL = P::set1(in.invL), invH = P::set1(in.invH), one = P::set1(1.0);
    P w = P::zero(), wy0 = w, wy1 = w, wy2 = w, wyy00 = w, wyy01 = w, wyy02 = w, wyy11 = w, wyy12 = w, wyy22 = w;
    P inL = w;  // a count, as doubles: exact below 2^53
    std::size_t nH = 0;
    for (std::size_t t = 0; t < n; t += 4) {
        P px, py, pz, pv;
        load4(in, in.hit + t, px, py, pz, pv);
        const P y0 = px - x0, y1 = py - x1, y2 = pz - x2;  // x_j - x_i, exact far from the origin
        const P d2 = (y0 * y0 + y1 * y1) + y2 * y2;        // as Eigen's squaredNorm()
        const P isL = lessThan(d2, limitL);
        const int isH = lessThan(d2, limitH).mask();
        for (int b = 0; b < 4; ++b) {
            in.hitH[nH] = in.hit[t + b];
            nH += (isH >> b) & 1;
        }
        const P wl = bitAnd(isL, splineShape4(sqrt(d2) * invL));
        const P a0 = wl * y0, a1 = wl * y1, a2 = wl * y2;
        w = w + wl;
        wy0 = wy0 + a0;
        wy1 = wy1 + a1;
        wy2 = wy2 + a2;
        wyy00 = wyy00 + a0 * y0;
        wyy01 = wyy01 + a0 * y1;
        wyy02 = wyy02 + a0 * y2;
        wyy11 = wyy11 + a1 * y1;
        wyy12 = wyy12 + a1 * y2;
        wyy22 = wyy22 + a2 * y2;
        inL = inL + bitAnd(isL, one);
    }
    Output out;
    out.inH = std::int64_t(nH);
    while (nH % 4) in.hitH[nH++] = in.sentinel;
    P colour = P::zero();
    for (std::size_t t = 0; t < nH; t += 4) {
        P px, py, pz, pv;
        load4(in, in.hitH + t, px, py, pz, pv);
        const P y0 = px - x0, y1 = py - x1, y2 = pz - x2;
        const P d2 = (y0 * y0 + y1 * y1) + y2 * y2;
        const P wh = bitAnd(lessThan(d2, limitH), splineShape4(sqrt(d2) * invH));  // 0 for the sentinel
        colour = colour + pv * wh;
    }
    out.w = addLanes(w);
    out.wy[0] = addLanes(wy0);
    out.wy[1] = addLanes(wy1);
    out.wy[2] = addLanes(wy2);
    out.wyy[0] = addLanes(wyy00);
    out.wyy[1] = addLanes(wyy01);
    out.wyy[2] = addLanes(wyy02);
    out.wyy[3] = addLanes(wyy11);
    out.wyy[4] = addLanes(wyy12);
    out.wyy[5] = addLanes(wyy22);
    out.colour = addLanes(colour);
    out.inL = std::int64_t(addLanes(inL));
    return out;
}

// ---- packs -------------------------------------------------------------------------------
// P::set1, P::zero, + - *, sqrt, max(a, b) = a > b ? a : b, lessThan (a mask: all bits set or
// none per lane), bitAnd, select(mask, a, b), mask() (lane k -> bit k), store, transpose (4
// points of x, y, z, volume -> 4 packs).

#if defined(__AVX2__)
struct PackAvx2 {
    __m256d v;
    static PackAvx2 set1(double a) { return {_mm256_set1_pd(a)}; }
    static PackAvx2 zero() { return {_mm256_setzero_pd()}; }
    friend PackAvx2 operator+(PackAvx2 a, PackAvx2 b) { return {_mm256_add_pd(a.v, b.v)}; }
    friend PackAvx2 operator-(PackAvx2 a, PackAvx2 b) { return {_mm256_sub_pd(a.v, b.v)}; }
    friend PackAvx2 operator*(PackAvx2 a, PackAvx2 b) { return {_mm256_mul_pd(a.v, b.v)}; }
    friend PackAvx2 sqrt(PackAvx2 a) { return {_mm256_sqrt_pd(a.v)}; }
    friend PackAvx2 max(PackAvx2 a, PackAvx2 b) { return {_mm256_max_pd(a.v, b.v)}; }
    friend PackAvx2 lessThan(PackAvx2 a, PackAvx2 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
    friend PackAvx2 bitAnd(PackAvx2 m, PackAvx2 a) { return {_mm256_and_pd(m.v, a.v)}; }
    friend PackAvx2 select(PackAvx2 m, PackAvx2 a, PackAvx2 b) { return {_mm256_blendv_pd(b.v, a.v, m.v)}; }
    int mask() const { return _mm256_movemask_pd(v); }
    void store(double* out) const { _mm256_storeu_pd(out, v); }
    static void transpose(const double* p0, const double* p1, const double* p2, const double* p3, PackAvx2& x,
                          PackAvx2& y, PackAvx2& z, PackAvx2& w) {
        const __m256d r0 = _mm256_loadu_pd(p0), r1 = _mm256_loadu_pd(p1);
        const __m256d r2 = _mm256_loadu_pd(p2), r3 = _mm256_loadu_pd(p3);
        const __m256d xz01 = _mm256_unpacklo_pd(r0, r1), yw01 = _mm256_unpackhi_pd(r0, r1);
        const __m256d xz23 = _mm256_unpacklo_pd(r2, r3), yw23 = _mm256_unpackhi_pd(r2, r3);
        x.v = _mm256_permute2f128_pd(xz01, xz23, 0x20);
        z.v = _mm256_permute2f128_pd(xz01, xz23, 0x31);
        y.v = _mm256_permute2f128_pd(yw01, yw23, 0x20);
        w.v = _mm256_permute2f128_pd(yw01, yw23, 0x31);
    }
};
#endif

#if defined(__SSE2__)
struct PackSse2 {
    __m128d lo, hi;  // lanes 0-1, 2-3
    static PackSse2 set1(double a) { return {_mm_set1_pd(a), _mm_set1_pd(a)}; }
    static PackSse2 zero() { return {_mm_setzero_pd(), _mm_setzero_pd()}; }
    friend PackSse2 operator+(PackSse2 a, PackSse2 b) { return {_mm_add_pd(a.lo, b.lo), _mm_add_pd(a.hi, b.hi)}; }
    friend PackSse2 operator-(PackSse2 a, PackSse2 b) { return {_mm_sub_pd(a.lo, b.lo), _mm_sub_pd(a.hi, b.hi)}; }
    friend PackSse2 operator*(PackSse2 a, PackSse2 b) { return {_mm_mul_pd(a.lo, b.lo), _mm_mul_pd(a.hi, b.hi)}; }
    friend PackSse2 sqrt(PackSse2 a) { return {_mm_sqrt_pd(a.lo), _mm_sqrt_pd(a.hi)}; }
    friend PackSse2 max(PackSse2 a, PackSse2 b) { return {_mm_max_pd(a.lo, b.lo), _mm_max_pd(a.hi, b.hi)}; }
    friend PackSse2 lessThan(PackSse2 a, PackSse2 b) { return {_mm_cmplt_pd(a.lo, b.lo), _mm_cmplt_pd(a.hi, b.hi)}; }
    friend PackSse2 bitAnd(PackSse2 m, PackSse2 a) { return {_mm_and_pd(m.lo, a.lo), _mm_and_pd(m.hi, a.hi)}; }
    friend PackSse2 select(PackSse2 m, PackSse2 a, PackSse2 b) {
        return {_mm_or_pd(_mm_and_pd(m.lo, a.lo), _mm_andnot_pd(m.lo, b.lo)),
                _mm_or_pd(_mm_and_pd(m.hi, a.hi), _mm_andnot_pd(m.hi, b.hi))};
    }
    int mask() const { return _mm_movemask_pd(lo) | (_mm_movemask_pd(hi) << 2); }
    void store(double* out) const {
        _mm_storeu_pd(out, lo);
        _mm_storeu_pd(out + 2, hi);
    }
    static void transpose(const double* p0, const double* p1, const double* p2, const double* p3, PackSse2& x,
                          PackSse2& y, PackSse2& z, PackSse2& w) {
        half(p0, p1, x.lo, y.lo, z.lo, w.lo);
        half(p2, p3, x.hi, y.hi, z.hi, w.hi);
    }
    static void half(const double* a, const double* b, __m128d& x, __m128d& y, __m128d& z, __m128d& w) {
        const __m128d xya = _mm_loadu_pd(a), xyb = _mm_loadu_pd(b);
        const __m128d zwa = _mm_loadu_pd(a + 2), zwb = _mm_loadu_pd(b + 2);
        x = _mm_unpacklo_pd(xya, xyb);
        y = _mm_unpackhi_pd(xya, xyb);
        z = _mm_unpacklo_pd(zwa, zwb);
        w = _mm_unpackhi_pd(zwa, zwb);
    }
};
#endif

/// Plain C++: the reference for the packs above, and the code on other processors.
struct PackScalar {
    double v[4];
    template <class F>
    static PackScalar map(F f) {
        PackScalar r;
        for (int k = 0; k < 4; ++k) r.v[k] = f(k);
        return r;
    }
    static std::uint64_t bits(double a) {
        std::uint64_t b;
        std::memcpy(&b, &a, sizeof b);
        return b;
    }
    static double fromBits(std::uint64_t b) {
        double a;
        std::memcpy(&a, &b, sizeof a);
        return a;
    }
    static PackScalar set1(double a) { return map([&](int) { return a; }); }
    static PackScalar zero() { return set1(0.0); }
    friend PackScalar operator+(PackScalar a, PackScalar b) { return map([&](int k) { return a.v[k] + b.v[k]; }); }
    friend PackScalar operator-(PackScalar a, PackScalar b) { return map([&](int k) { return a.v[k] - b.v[k]; }); }
    friend PackScalar operator*(PackScalar a, PackScalar b) { return map([&](int k) { return a.v[k] * b.v[k]; }); }
    friend PackScalar sqrt(PackScalar a) { return map([&](int k) { return __builtin_sqrt(a.v[k]); }); }
    friend PackScalar max(PackScalar a, PackScalar b) {
        return map([&](int k) { return a.v[k] > b.v[k] ? a.v[k] : b.v[k]; });
    }
    friend PackScalar lessThan(PackScalar a, PackScalar b) {
        return map([&](int k) { return fromBits(a.v[k] < b.v[k] ? ~std::uint64_t(0) : 0); });
    }
    friend PackScalar bitAnd(PackScalar m, PackScalar a) {
        return map([&](int k) { return fromBits(bits(m.v[k]) & bits(a.v[k])); });
    }
    friend PackScalar select(PackScalar m, PackScalar a, PackScalar b) {
        return map([&](int k) { return bits(m.v[k]) ? a.v[k] : b.v[k]; });
    }
    int mask() const {
        int m = 0;
        for (int k = 0; k < 4; ++k) m |= int(bits(v[k]) >> 63) << k;
        return m;
    }
    void store(double* out) const { std::memcpy(out, v, sizeof v); }
    static void transpose(const double* p0, const double* p1, const double* p2, const double* p3, PackScalar& x,
                          PackScalar& y, PackScalar& z, PackScalar& w) {
        const double* p[4] = {p0, p1, p2, p3};
        for (int k = 0; k < 4; ++k) {
            x.v[k] = p[k][0];
            y.v[k] = p[k][1];
            z.v[k] = p[k][2];
            w.v[k] = p[k][3];
        }
    }
};

}  // namespace

}  // namespace aniso::sums
