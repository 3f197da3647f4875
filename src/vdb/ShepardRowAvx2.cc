// addShepardParticle (vdb/ShepardRow.h) in AVX2: this file alone is built with -mavx2 (and no
// contraction to fused multiply-adds); VelocityField.cc calls it only on a processor that has
// AVX2. Each lane does the SSE2 version's operations in the same order, so the sums get the
// same bits: lanes outside the row or h add +0 (sums are never -0).
#include "vdb/ShepardRow.h"

#if !defined(__AVX2__)
#error "ShepardRowAvx2.cc must be compiled with -mavx2"
#endif

#include <immintrin.h>

namespace aniso::velocity {

void addShepardParticleAvx2(const LeafParticle& p, const std::uint64_t* words, LeafSums out) {
    const __m256d uz = _mm256_set1_pd(p.u[2]), hn2 = _mm256_set1_pd(p.hn2);
    const __m256d one = _mm256_set1_pd(1.0), half = _mm256_set1_pd(0.5), six = _mm256_set1_pd(6.0),
                  two = _mm256_set1_pd(2.0);
    const __m256d scale = _mm256_set1_pd(p.exactInverse ? p.invHn : p.hn);
    const __m256d v[3] = {_mm256_set1_pd(p.v[0]), _mm256_set1_pd(p.v[1]), _mm256_set1_pd(p.v[2])};
    const __m256i laneBit = _mm256_setr_epi64x(1, 2, 4, 8);
    const __m256d dz[2] = {_mm256_sub_pd(_mm256_setr_pd(0.0, 1.0, 2.0, 3.0), uz),
                           _mm256_sub_pd(_mm256_setr_pd(4.0, 5.0, 6.0, 7.0), uz)};
    const __m256d dz2[2] = {_mm256_mul_pd(dz[0], dz[0]), _mm256_mul_pd(dz[1], dz[1])};
    forEachShepardRow(p, words, [&](double dxy2Row, unsigned row, int n) {
        const __m256d dxy2 = _mm256_set1_pd(dxy2Row);
        for (int half4 = 0; half4 < 2; ++half4) {
            const unsigned bits = (row >> (4 * half4)) & 15u;
            if (!bits) continue;
            const __m256d d2 = _mm256_add_pd(dxy2, dz2[half4]);
            const __m256d lanes = _mm256_castsi256_pd(
                _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x(bits), laneBit), laneBit));
            const __m256d in = _mm256_and_pd(lanes, _mm256_cmp_pd(d2, hn2, _CMP_LT_OS));
            if (!_mm256_movemask_pd(in)) continue;
            const __m256d r = _mm256_sqrt_pd(d2);
            const __m256d q = p.exactInverse ? _mm256_mul_pd(r, scale) : _mm256_div_pd(r, scale);
            const __m256d a = _mm256_sub_pd(one, q);
            const __m256d inner = _mm256_sub_pd(one, _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(six, q), q), a));
            const __m256d outer = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(two, a), a), a);
            const __m256d near = _mm256_cmp_pd(q, half, _CMP_LT_OS);
            const __m256d w = _mm256_and_pd(in, _mm256_or_pd(_mm256_and_pd(near, inner), _mm256_andnot_pd(near, outer)));
            const int z = n + 4 * half4;
            _mm256_store_pd(out.w + z, _mm256_add_pd(_mm256_load_pd(out.w + z), w));
            for (int k = 0; k < 3; ++k)
                _mm256_store_pd(out.s[k] + z, _mm256_add_pd(_mm256_load_pd(out.s[k] + z), _mm256_and_pd(in, _mm256_mul_pd(w, v[k]))));
        }
    });
}

}  // namespace aniso::velocity
