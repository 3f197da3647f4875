#include "vdb/KernelSetup.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace aniso::raster {

KernelSetup kernelSetup(const Splat& s, double voxel) {
    KernelSetup k;
    k.centre = s.centre;
    k.g = s.g;
    k.gx = s.g.col(0) * float(voxel);
    k.gy = s.g.col(1) * float(voxel);
    k.gz = s.g.col(2) * float(voxel);
    k.gzz = k.gz.squaredNorm();
    k.gyy = k.gy.squaredNorm();
    k.db2 = 2.0f * k.gy.dot(k.gz);
    k.amp = s.amplitude;
    k.invGzz = 1.0f / k.gzz;
    const float gyz = k.gy.dot(k.gz);
    k.ay = k.gy.squaredNorm() - gyz * gyz * k.invGzz;
    k.invAy = 1.0f / k.ay;
    k.k = gyz * k.invGzz;
    return k;
}

KernelSetups kernelSetups(const FieldSplats& fs, double voxel) {
    KernelSetups k;
    const std::size_t n = fs.splats.size();
    k.index.resize(n);
    std::uint32_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
        k.index[i] = count;
        count += fs.splats[i].constant ? 0u : 1u;
    }
    k.setup.resize(count);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
            if (!fs.splats[i].constant) k.setup[k.index[i]] = kernelSetup(fs.splats[i], voxel);
    });
    return k;
}

namespace {
/// floor and ceil of t in [-64, 64] by truncation of a positive number (std::floor and std::ceil
/// are several instructions each without SSE4.1).
inline int floorSmall(float t) { return int(t + 65.0f) - 65; }
inline int ceilSmall(float t) { return 65 - int(65.0f - t); }
}  // namespace

// SSE2: 4 slices per instruction (the square root of a slice costs more than a row).
void sliceRowRanges(const KernelSetup& s, const Eigen::Vector3f& r0, int n, int yLeafLo, int yLeafHi, int* ylo,
                    int* yhi) {
    if (!(s.ay > 0.0f)) {  // only for a singular G (never): every row
        for (int x = 0; x < n; ++x) ylo[x] = yLeafLo, yhi[x] = yLeafHi;
        return;
    }
    const Eigen::Vector3f &gx = s.gx, &gy = s.gy, &gz = s.gz;
#if defined(__SSE2__)
    const __m128 vk = _mm_set1_ps(s.k), vinvGzz = _mm_set1_ps(s.invGzz), vay = _mm_set1_ps(s.ay),
                 vinvAy = _mm_set1_ps(s.invAy), one = _mm_set1_ps(1.0f), lim = _mm_set1_ps(64.0f),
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
        const float uz = u.dot(gz), by = u.dot(gy) - uz * s.k, cy = u.squaredNorm() - uz * uz * s.invGzz - 1.0f;
        const float dy = by * by - s.ay * cy;
        if (!(dy > 0.0f)) {
            ylo[x] = yLeafHi + 1, yhi[x] = yLeafHi;
            continue;
        }
        const float root = std::sqrt(dy);
        ylo[x] = std::max(yLeafLo, yLeafLo + ceilSmall(std::clamp((-by - root) * s.invAy, -64.0f, 64.0f)) - 1);
        yhi[x] = std::min(yLeafHi, yLeafLo + floorSmall(std::clamp((-by + root) * s.invAy, -64.0f, 64.0f)) + 1);
    }
#endif
}

}  // namespace aniso::raster
