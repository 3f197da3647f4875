#include "vdb/InteriorLeaves.h"

#include <algorithm>
#include <limits>

namespace aniso::raster {

float deepInteriorValue(const FieldSplats& fs, const std::uint32_t* first, const std::uint32_t* last,
                        const openvdb::Coord& origin, double voxelSize, double above) {
    // r_k = G (x_k - centre) = r_0 + f_x a_x + f_y a_y + f_z a_z at the probes x_k = origin +
    // 7 (f_x, f_y, f_z) voxels, f in {0, 1/2, 1}: one matrix product per splat, in float.
    static constexpr float kProbe[9][3] = {{0.5f, 0.5f, 0.5f}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1},
                                           {1, 1, 0},          {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
    const double v = voxelSize;
    const float span = float((kLeafDim - 1) * v);
    // 9 probes per splat until all 9 sums are above the threshold (checked every 16 splats),
    // then the centre's alone (the tile value): the same sums in the same order.
    double sum[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    const Eigen::Vector3d corner(origin.x() * v, origin.y() * v, origin.z() * v);
    const std::uint32_t* p = first;
    while (p != last) {
        const std::uint32_t* end = last - p > 16 ? p + 16 : last;
        for (; p != end; ++p) {
            const Splat& s = fs.splats[*p];
            const Eigen::Vector3f r0 = s.g * (corner - s.centre).cast<float>();
            const Eigen::Vector3f ax = s.g.col(0) * span, ay = s.g.col(1) * span, az = s.g.col(2) * span;
            for (int k = 0; k < 9; ++k) {
                const Eigen::Vector3f r = r0 + kProbe[k][0] * ax + kProbe[k][1] * ay + kProbe[k][2] * az;
                if (r.squaredNorm() < 1.0f) sum[k] += s.amplitude;
            }
        }
        if (std::all_of(sum, sum + 9, [&](double value) { return value > above; })) break;
    }
    for (; p != last; ++p) {
        const Splat& s = fs.splats[*p];
        const Eigen::Vector3f r0 = s.g * (corner - s.centre).cast<float>();
        const Eigen::Vector3f r = r0 + 0.5f * (s.g.col(0) * span) + 0.5f * (s.g.col(1) * span) + 0.5f * (s.g.col(2) * span);
        if (r.squaredNorm() < 1.0f) sum[0] += s.amplitude;
    }
    for (double value : sum)
        if (!(value > above)) return 0.0f;
    return float(sum[0]);
}

std::uint64_t erodedRows(const std::uint16_t (&m)[10][10]) {
    std::uint16_t ez[10][10], ey[10][8];
    for (int px = 0; px < 10; ++px)
        for (int py = 0; py < 10; ++py) ez[px][py] = m[px][py] & std::uint16_t(m[px][py] << 1) & (m[px][py] >> 1);
    for (int px = 0; px < 10; ++px)
        for (int y = 0; y < kLeafDim; ++y) ey[px][y] = ez[px][y] & ez[px][y + 1] & ez[px][y + 2];
    std::uint64_t rows = 0;
    for (int x = 0; x < kLeafDim; ++x)
        for (int y = 0; y < kLeafDim; ++y) {
            const unsigned e = ey[x][y] & ey[x + 1][y] & ey[x + 2][y];
            if (((e >> 1) & 0xFFu) == 0xFFu) rows |= std::uint64_t(1) << ((x << 3) + y);
        }
    return rows;
}



std::uint64_t settledRows(const LeafBins& bins, std::size_t L, const std::vector<LeafT*>& leaves,
                          const std::vector<float>& tiles, float iso) {
    // 1. The leaf's own voxels, the block's rim taken as above: no rows here, none at all
    //    (most leaves near the surface stop here, before the 26 neighbour look-ups).
    const float* own = leaves[L]->buffer().data();
    std::uint16_t m[10][10];
    for (int px = 0; px < 10; ++px)
        for (int py = 0; py < 10; ++py) {
            if (px == 0 || px == 9 || py == 0 || py == 9) {
                m[px][py] = 0x3FF;
                continue;
            }
            const float* row = own + ((px - 1) << 6) + ((py - 1) << 3);
            std::uint16_t bits = 0x201;
            for (int z = 0; z < kLeafDim; ++z) bits |= std::uint16_t((row[z] > iso) << (z + 1));
            m[px][py] = bits;
        }
    if (erodedRows(m) == 0) return 0;
    // 2. The rim from the 26 neighbours: a deep-interior tile is above, no leaf is below.
    static const std::vector<float> kAbove(LeafT::SIZE, std::numeric_limits<float>::infinity());
    const float* nb[3][3][3];  // nullptr: no values (background 0)
    const openvdb::Coord& origin = bins.origin[L];
    for (int dx = 0; dx < 3; ++dx)
        for (int dy = 0; dy < 3; ++dy)
            for (int dz = 0; dz < 3; ++dz) {
                const openvdb::Coord o = origin.offsetBy((dx - 1) * kLeafDim, (dy - 1) * kLeafDim, (dz - 1) * kLeafDim);
                const auto it = std::lower_bound(bins.origin.begin(), bins.origin.end(), o);
                const float* p = nullptr;
                if (it != bins.origin.end() && *it == o) {
                    const std::size_t k = std::size_t(it - bins.origin.begin());
                    p = tiles[k] > 0.0f ? kAbove.data() : leaves[k] ? leaves[k]->buffer().data() : nullptr;
                }
                nb[dx][dy][dz] = p;
            }
    for (int px = 0; px < 10; ++px)
        for (int py = 0; py < 10; ++py) {
            const int x = px - 1, y = py - 1;
            const int dx = x < 0 ? 0 : x < kLeafDim ? 1 : 2, dy = y < 0 ? 0 : y < kLeafDim ? 1 : 2;
            const int row = ((x & 7) << 6) + ((y & 7) << 3);
            std::uint16_t bits = dx == 1 && dy == 1 ? std::uint16_t(m[px][py] & 0x1FE) : std::uint16_t(0);
            for (int dz = 0; dz < 3; ++dz) {
                const float* p = nb[dx][dy][dz];
                if (!p || (dz == 1 && dx == 1 && dy == 1)) continue;
                if (dz == 1) {
                    for (int z = 0; z < kLeafDim; ++z) bits |= std::uint16_t((p[row + z] > iso) << (z + 1));
                } else {
                    bits |= std::uint16_t((p[row + (dz == 0 ? 7 : 0)] > iso) << (dz == 0 ? 0 : 9));
                }
            }
            m[px][py] = bits;
        }
    return erodedRows(m);
}

}  // namespace aniso::raster
