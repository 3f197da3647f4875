#include "sph/ZOrder.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace aniso::sph {

namespace {
std::uint64_t spread(std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
}
std::uint64_t clamp21(std::int64_t v) { return std::uint64_t(std::clamp<std::int64_t>(v, 0, (1 << 21) - 1)); }
}  // namespace

std::uint64_t mortonCode(std::int64_t i, std::int64_t j, std::int64_t k) {
    return spread(clamp21(i)) | (spread(clamp21(j)) << 1) | (spread(clamp21(k)) << 2);
}

std::vector<std::uint32_t> zOrderPermutation(const std::vector<Vec3d>& x, double cellSize) {
    const std::size_t n = x.size();
    std::vector<std::uint32_t> perm(n);
    if (n == 0) return perm;
    Vec3d lo = x[0];
    for (const Vec3d& p : x) lo = lo.cwiseMin(p);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
            const Vec3d c = (x[i] - lo) / cellSize;
            keyed[i] = {mortonCode(std::int64_t(c.x()), std::int64_t(c.y()), std::int64_t(c.z())), std::uint32_t(i)};
        }
    });
    tbb::parallel_sort(keyed.begin(), keyed.end());
    for (std::size_t s = 0; s < n; ++s) perm[s] = keyed[s].second;
    return perm;
}

}  // namespace aniso::sph
