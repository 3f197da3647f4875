#include "surface/SpatialOrder.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace aniso {

namespace {
/// The 10 low bits of v spread to every third bit (bit i -> bit 3i).
std::uint32_t spread(std::uint32_t v) {
    v &= 0x3ffu;
    v = (v | (v << 16)) & 0x030000ffu;
    v = (v | (v << 8)) & 0x0300f00fu;
    v = (v | (v << 4)) & 0x030c30c3u;
    v = (v | (v << 2)) & 0x09249249u;
    return v;
}
}  // namespace

std::uint32_t mortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    return spread(x) | (spread(y) << 1) | (spread(z) << 2);
}

std::vector<std::uint32_t> mortonOrder(const std::vector<Eigen::Vector3f>& points) {
    const std::size_t n = points.size();
    if (n > std::size_t(UINT32_MAX)) throw std::out_of_range("morton order: more than 4294967295 points");
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
    Eigen::Vector3f hi = -lo;
    for (const Eigen::Vector3f& p : points)
        if (p.allFinite()) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    // cells per unit: 1024 cells over the longest extent (a cube: the curve's cells stay cubes)
    const float extent = (hi - lo).maxCoeff();
    const float perUnit = extent > 0 ? 1023.0f / extent : 0.0f;
    std::vector<std::uint64_t> keys(n);  // code << 32 | index: unique, so the sort is deterministic
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3f& p = points[i];
        std::uint32_t c[3] = {0, 0, 0};
        if (p.allFinite())
            for (int a = 0; a < 3; ++a) c[a] = std::min(1023u, std::uint32_t((p[a] - lo[a]) * perUnit));
        keys[i] = (std::uint64_t(mortonCode(c[0], c[1], c[2])) << 32) | i;
    }
    tbb::parallel_sort(keys.begin(), keys.end());
    std::vector<std::uint32_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = std::uint32_t(keys[i]);
    return order;
}

}  // namespace aniso
