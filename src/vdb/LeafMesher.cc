// The leaf mesher (vdb/LeafMesher.h). OpenVDB's tables and cell functions (sEdgeGroupTable,
// sAmbiguousFace, correctCellSigns, computeCellPoints: openvdb/tools/VolumeToMesh.h, MPL-2.0,
// Copyright Contributors to the OpenVDB Project) are used as they are, so every point is
// computed with VolumeToMesh's arithmetic.
#include "vdb/LeafMesher.h"

#include <openvdb/tools/VolumeToMesh.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

namespace aniso {

namespace {

namespace vtm = openvdb::tools::volume_to_mesh_internal;
using FloatTree = openvdb::FloatTree;
using LeafT = FloatTree::LeafNodeType;
using Accessor = openvdb::tree::ValueAccessor<const FloatTree>;

/// Where a leaf-sized block sits in the tree's order (root table by coordinates, then the
/// children of the 32^3 and 16^3 internal nodes by offset, x major): the order of
/// Tree::getNodes, hence of VolumeToMesh's leaves, points and polygon pools. A block's key is
/// its root node relative to the least one (10 bits an axis: grids up to 4M voxels across),
/// then its offsets in the two internal nodes, x major: keys sort in tree order, and give the
/// block's origin back.
struct TreeOrder {
    int base[3];  ///< the least root node coordinates (voxel >> 12) of the blocks
    static constexpr int rootBits = 10;
    /// The order of the blocks at `origins`, or nothing if they span more than 2^rootBits root nodes.
    static std::optional<TreeOrder> of(const std::vector<openvdb::Coord>& origins) {
        TreeOrder t;
        int hi[3];
        for (int a = 0; a < 3; ++a) t.base[a] = std::numeric_limits<int>::max(), hi[a] = std::numeric_limits<int>::min();
        for (const openvdb::Coord& c : origins)
            for (int a = 0; a < 3; ++a) t.base[a] = std::min(t.base[a], c[a] >> 12), hi[a] = std::max(hi[a], c[a] >> 12);
        for (int a = 0; a < 3; ++a)
            if (!origins.empty() && std::int64_t(hi[a]) - t.base[a] >= (1 << rootBits)) return std::nullopt;
        return t;
    }
    bool holds(const openvdb::Coord& c) const {
        for (int a = 0; a < 3; ++a)
            if ((c[a] >> 12) < base[a] || std::int64_t(c[a] >> 12) - base[a] >= (1 << rootBits)) return false;
        return true;
    }
    std::uint64_t key(const openvdb::Coord& c) const {  // c within holds()
        std::uint64_t k = 0;
        for (int a = 0; a < 3; ++a) k = k << rootBits | std::uint64_t((c[a] >> 12) - base[a]);
        for (int a = 0; a < 3; ++a) k = k << 5 | std::uint64_t((c[a] >> 7) & 31);
        for (int a = 0; a < 3; ++a) k = k << 4 | std::uint64_t((c[a] >> 3) & 15);
        return k;
    }
    openvdb::Coord origin(std::uint64_t k) const {
        openvdb::Coord c;
        for (int a = 0; a < 3; ++a) {
            const int s = 2 - a;
            const std::int64_t root = std::int64_t((k >> (27 + rootBits * s)) & ((1u << rootBits) - 1)) + base[a];
            c[a] = int(root * 4096 + std::int64_t((k >> (12 + 5 * s)) & 31) * 128 + std::int64_t((k >> (4 * s)) & 15) * 8);
        }
        return c;
    }
};

/// The sides of iso and active states of a block's cell corners: voxels origin + (0..8)^3 (the
/// block and one layer of its +x, +y, +z neighbours), as rows of bits in z.
struct CornerBits {
    std::uint16_t active[9][9];  ///< bit z: voxel (x, y, z) active (a leaf's active voxel or an active tile)
    std::uint16_t inside[9][9];  ///< bit z: value < iso (VolumeToMesh's isInsideValue)
};

/// The values of the same corners.
struct CornerValues {
    float v[9][9][9];
};

/// One of the 8 leaf-sized regions the corners span: a leaf or a constant (tile or background).
struct Region {
    const LeafT* leaf = nullptr;
    float value = 0.0f;
    bool active = false;
};

Region regionAt(const Accessor& acc, const openvdb::Coord& c) {
    Region r;
    if ((r.leaf = acc.probeConstLeaf(c))) return r;
    r.active = acc.probeValue(c, r.value);
    return r;
}

/// Bit z (0..7): the 8 values at p below iso.
inline std::uint16_t rowBelow(const float* p, float iso) {
#if defined(__SSE2__)
    const __m128 t = _mm_set1_ps(iso);
    return std::uint16_t(_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(p), t)) | _mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(p + 4), t)) << 4);
#else
    std::uint16_t b = 0;
    for (int z = 0; z < 8; ++z) b |= std::uint16_t(p[z] < iso) << z;
    return b;
#endif
}

/// Region s (bits x, y, z: 0 the block itself, 1 the one-voxel layer beyond it) of the corners
/// of the block at o: its x, y, z ranges in the 9^3 corners and its source.
struct RegionSpan {
    int x0, x1, y0, y1, z0, z1;
    Region r;
    RegionSpan(const Accessor& acc, const openvdb::Coord& o, int s) {
        const int sx = s >> 2, sy = (s >> 1) & 1, sz = s & 1;
        x0 = 8 * sx, x1 = sx ? 9 : 8, y0 = 8 * sy, y1 = sy ? 9 : 8, z0 = 8 * sz, z1 = sz ? 9 : 8;
        r = regionAt(acc, o.offsetBy(x0, y0, z0));
    }
};

void gatherBits(const Accessor& acc, const openvdb::Coord& o, float iso, CornerBits& k) {
    for (int s = 0; s < 8; ++s) {  // z = 0..7 (s even) before z = 8 (s odd) of the same rows
        const RegionSpan g(acc, o, s);
        for (int x = g.x0; x < g.x1; ++x)
            for (int y = g.y0; y < g.y1; ++y) {
                std::uint16_t on, in;
                if (g.r.leaf) {
                    const int base = ((x - g.x0) << 6) | ((y - g.y0) << 3);
                    const float* src = g.r.leaf->buffer().data() + base;
                    if (!g.z0) {
                        in = rowBelow(src, iso);
                        on = std::uint16_t((g.r.leaf->getValueMask().getWord<std::uint64_t>(x - g.x0) >> (8 * (y - g.y0))) & 0xFF);
                    } else {
                        in = std::uint16_t(src[0] < iso ? 1u << 8 : 0u);
                        on = std::uint16_t(g.r.leaf->isValueOn(openvdb::Index(base)) ? 1u << 8 : 0u);
                    }
                } else {
                    const std::uint16_t span = std::uint16_t(((1u << (g.z1 - g.z0)) - 1) << g.z0);
                    on = g.r.active ? span : 0;
                    in = g.r.value < iso ? span : 0;
                }
                if (!g.z0) k.active[x][y] = on, k.inside[x][y] = in;
                else k.active[x][y] |= on, k.inside[x][y] |= in;
            }
    }
}

void gatherValues(const Accessor& acc, const openvdb::Coord& o, CornerValues& k) {
    for (int s = 0; s < 8; ++s) {
        const RegionSpan g(acc, o, s);
        for (int x = g.x0; x < g.x1; ++x)
            for (int y = g.y0; y < g.y1; ++y) {
                if (g.r.leaf) {
                    const float* src = g.r.leaf->buffer().data() + (((x - g.x0) << 6) | ((y - g.y0) << 3));
                    if (!g.z0) std::memcpy(&k.v[x][y][0], src, 8 * sizeof(float));
                    else k.v[x][y][8] = src[0];
                } else {
                    for (int z = g.z0; z < g.z1; ++z) k.v[x][y][z] = g.r.value;
                }
            }
    }
}

/// Whether an edge between two voxels of the block crosses iso with both ends inactive:
/// VolumeToMesh skips such edges, this mesher would not.
bool crossesBetweenInactive(const CornerBits& k) {
    // None without inactive voxels on both sides of iso (the rasteriser's fields: all below)
    std::uint16_t inactiveIn = 0, inactiveOut = 0;
    for (int x = 0; x < 9; ++x)
        for (int y = 0; y < 9; ++y) {
            inactiveIn |= std::uint16_t(~k.active[x][y] & k.inside[x][y]);
            inactiveOut |= std::uint16_t(~k.active[x][y] & ~k.inside[x][y]);
        }
    if (!(inactiveIn & 0x1FF) || !(inactiveOut & 0x1FF)) return false;
    std::uint16_t bad = 0;
    for (int x = 0; x < 9; ++x)
        for (int y = 0; y < 9; ++y) {
            const std::uint16_t in = k.inside[x][y], off = std::uint16_t(~k.active[x][y]);
            bad |= std::uint16_t((in ^ (in >> 1)) & off & (off >> 1) & 0xFF);  // z edges
            if (y < 8) bad |= std::uint16_t((in ^ k.inside[x][y + 1]) & off & ~k.active[x][y + 1] & 0x1FF);
            if (x < 8) bad |= std::uint16_t((in ^ k.inside[x + 1][y]) & off & ~k.active[x + 1][y] & 0x1FF);
        }
    return bad != 0;
}

/// The cells of row (x, y) (bit z) whose 8 corners are not all on one side of iso.
std::uint8_t mixedCells(const CornerBits& k, int x, int y) {
    const std::uint16_t r[4] = {k.inside[x][y], k.inside[x + 1][y], k.inside[x][y + 1], k.inside[x + 1][y + 1]};
    unsigned allIn = 0xFF, allOut = 0xFF;
    for (std::uint16_t a : r) allIn &= a & (a >> 1), allOut &= ~a & ~(a >> 1);
    return std::uint8_t(~(allIn | allOut) & 0xFF);
}

/// VolumeToMesh's sign bits of cell (x, y, z): corners in its order (0: i,j,k; 1: i+1,j,k;
/// 2: i+1,j,k+1; 3: i,j,k+1; 4: i,j+1,k; 5: i+1,j+1,k; 6: i+1,j+1,k+1; 7: i,j+1,k+1).
std::uint8_t cellSigns(const CornerBits& k, int x, int y, int z) {
    const auto b = [&](int dx, int dy, int dz) { return unsigned(k.inside[x + dx][y + dy] >> (z + dz)) & 1u; };
    return std::uint8_t(b(0, 0, 0) | b(1, 0, 0) << 1 | b(1, 0, 1) << 2 | b(0, 0, 1) << 3 | b(0, 1, 0) << 4 | b(1, 1, 0) << 5 |
                        b(1, 1, 1) << 6 | b(0, 1, 1) << 7);
}

/// What pass 1 leaves of a block with surface cells: each cell's sign bits after VolumeToMesh's
/// ambiguity correction (0: no surface) and the number of the block's points before it.
struct BlockCells {
    std::uint8_t mixed[64];        ///< row x * 8 + y: bit z, cell (x, y, z) has surface
    std::uint8_t signs[512];       ///< 0 for a cell without surface
    std::uint16_t firstPoint[512]; ///< for cells with surface only
};

/// Calls f(x, y, z, c) for each cell with surface of a block, in leaf order (c = x * 64 + y * 8 + z).
template <class F>
inline void forEachSurfaceCell(const std::uint8_t (&mixed)[64], const F& f) {
    for (int row = 0; row < 64; ++row)
        for (unsigned m = mixed[row]; m; m &= m - 1) {
            const int z = __builtin_ctz(m);
            f(row >> 3, row & 7, z, (row << 3) | z);
        }
}

/// The point of edge group `e` of a cell with sign bits s, relative to the cell's first point.
inline std::uint32_t groupOffset(std::uint8_t s, int e) {
    return vtm::sEdgeGroupTable[s][0] > 1 ? std::uint32_t(vtm::sEdgeGroupTable[s][e] - 1) : 0u;
}

}  // namespace

std::optional<TriangleMesh> meshLeavesUniform(const openvdb::FloatGrid& grid, double isoValue, const openvdb::Coord& origin) {
    const FloatTree& tree = grid.tree();
    const float isoF = float(isoValue);
    // Active tiles: one leaf's size only; with any, no inactive tile on the other side of iso
    // from the background (VolumeToMesh marks cells one voxel beyond an active tile's faces).
    std::vector<openvdb::Coord> blocks;
    {
        auto it = tree.cbeginValueOn();
        it.setMaxDepth(FloatTree::ValueOnCIter::LEAF_DEPTH - 1);
        for (; it; ++it) {
            openvdb::CoordBBox box;
            it.getBoundingBox(box);
            if (box.dim() != openvdb::Coord(8)) return std::nullopt;
            blocks.push_back(box.min());
        }
    }
    if (!blocks.empty()) {
        const bool backgroundInside = tree.background() < isoF;
        auto it = tree.cbeginValueOff();
        it.setMaxDepth(FloatTree::ValueOffCIter::LEAF_DEPTH - 1);
        for (; it; ++it)
            if ((*it < isoF) != backgroundInside) return std::nullopt;
    }
    for (auto it = tree.cbeginLeaf(); it; ++it) blocks.push_back(it->origin());
    // The blocks that may own surface cells: each leaf and active tile, and its 7 neighbours
    // below (whose cells reach into it), in tree order.
    {
        const std::size_t n = blocks.size();
        blocks.resize(8 * n);
        for (std::size_t i = n; i-- > 0;)
            for (int d = 0; d < 8; ++d) blocks[8 * i + d] = blocks[i].offsetBy(-8 * (d >> 2), -8 * ((d >> 1) & 1), -8 * (d & 1));
    }
    const std::optional<TreeOrder> order = TreeOrder::of(blocks);
    if (!order) return std::nullopt;
    std::vector<std::uint64_t> keys(blocks.size());
    for (std::size_t i = 0; i < blocks.size(); ++i) keys[i] = order->key(blocks[i]);
    std::vector<openvdb::Coord>().swap(blocks);
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    const auto blockOrigin = [&](std::uint64_t k) { return order->origin(k); };
    const std::size_t blockCount = keys.size();

    // Pass 1: each block's cell signs, point and quad counts.
    std::vector<std::unique_ptr<BlockCells>> cells(blockCount);
    std::vector<std::uint32_t> pointCount(blockCount + 1, 0), quadCount(blockCount + 1, 0);
    std::atomic<bool> unsupported{false};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blockCount, 16), [&](const tbb::blocked_range<std::size_t>& r) {
        Accessor acc(tree);
        CornerBits k;
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
            const openvdb::Coord o = blockOrigin(keys[b]);
            gatherBits(acc, o, isoF, k);
            if (crossesBetweenInactive(k)) {
                unsupported = true;
                return;
            }
            std::uint8_t mixed[64];
            unsigned any = 0;
            for (int x = 0; x < 8; ++x)
                for (int y = 0; y < 8; ++y) any |= mixed[x * 8 + y] = mixedCells(k, x, y);
            if (!any) continue;
            auto data = std::make_unique<BlockCells>();
            std::memcpy(data->mixed, mixed, sizeof mixed);
            std::memset(data->signs, 0, sizeof data->signs);
            std::uint32_t points = 0, quads = 0;
            forEachSurfaceCell(mixed, [&](int x, int y, int z, int c) {
                data->firstPoint[c] = std::uint16_t(points);
                const std::uint8_t original = cellSigns(k, x, y, z);
                std::uint8_t s = original;
                if (const std::uint8_t face = vtm::sAmbiguousFace[s]) vtm::correctCellSigns(s, face, acc, o.offsetBy(x, y, z), isoF);
                data->signs[c] = s;
                points += vtm::sEdgeGroupTable[s][0];
                const unsigned in = original & 1u;
                quads += (in != ((original >> 1) & 1u)) + (in != ((original >> 4) & 1u)) + (in != ((original >> 3) & 1u));
            });
            pointCount[b] = points;
            quadCount[b] = quads;
            cells[b] = std::move(data);
        }
    });
    if (unsupported) return std::nullopt;
    // Where each block's points and quads start.
    std::vector<std::size_t> firstPoint(blockCount + 1, 0), firstQuad(blockCount + 1, 0);
    for (std::size_t b = 0; b < blockCount; ++b) {
        firstPoint[b + 1] = firstPoint[b] + pointCount[b];
        firstQuad[b + 1] = firstQuad[b] + quadCount[b];
    }
    std::vector<std::uint32_t>().swap(pointCount);
    std::vector<std::uint32_t>().swap(quadCount);
    TriangleMesh mesh;
    mesh.vertices.resize(firstPoint[blockCount]);
    mesh.triangles.resize(2 * firstQuad[blockCount]);
    const openvdb::Vec3d shift = -origin.asVec3d();
    // Inside as VolumeToMesh orients it: below iso for a level set, above for any other class.
    const bool invert = grid.getGridClass() != openvdb::GRID_LEVEL_SET;
    const auto blockIndex = [&](const openvdb::Coord& c) -> std::ptrdiff_t {
        if (!order->holds(c)) return -1;
        const std::uint64_t key = order->key(c);
        const auto it = std::lower_bound(keys.begin(), keys.end(), key);
        return it != keys.end() && *it == key ? it - keys.begin() : -1;
    };

    // Pass 2: points and quads, each block into its own range.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blockCount, 16), [&](const tbb::blocked_range<std::size_t>& r) {
        Accessor acc(tree);
        CornerValues k;
        std::array<openvdb::Vec3d, 4> points;
        std::array<double, 8> values;
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
            const BlockCells* own = cells[b].get();
            if (!own) continue;
            const openvdb::Coord o = blockOrigin(keys[b]);
            gatherValues(acc, o, k);
            // The cells of the block and of its 7 neighbours below, with their first points.
            const BlockCells* near[8] = {own};
            std::size_t nearFirst[8] = {firstPoint[b]};
            bool resolved[8] = {true, false, false, false, false, false, false, false};
            // Cell (x, y, z) of the block, each coordinate in -1..7: its sign bits and first point.
            const auto cellAt = [&](int x, int y, int z, std::uint8_t& s) -> std::uint32_t {
                const int d = (x < 0) << 2 | (y < 0) << 1 | (z < 0);
                if (!resolved[d]) {
                    const std::ptrdiff_t i = blockIndex(o.offsetBy(-8 * (d >> 2), -8 * ((d >> 1) & 1), -8 * (d & 1)));
                    near[d] = i >= 0 ? cells[std::size_t(i)].get() : nullptr;
                    nearFirst[d] = i >= 0 ? firstPoint[std::size_t(i)] : 0;
                    resolved[d] = true;
                }
                const BlockCells* n = near[d];
                const int c = ((x & 7) << 6) | ((y & 7) << 3) | (z & 7);
                s = n ? n->signs[c] : 0;
                if (!s) unsupported = true;  // VolumeToMesh would leave out the quad: not modelled
                return n ? std::uint32_t(nearFirst[d] + n->firstPoint[c]) : 0u;
            };
            Eigen::Vector3f* vertex = mesh.vertices.data() + firstPoint[b];
            std::array<std::uint32_t, 3>* tri = mesh.triangles.data() + 2 * firstQuad[b];
            const auto addQuad = [&](std::array<std::uint32_t, 4> q, bool reverse) {
                if (reverse) q = {q[3], q[2], q[1], q[0]};
                *tri++ = {q[0], q[2], q[1]};
                *tri++ = {q[0], q[3], q[2]};
            };
            forEachSurfaceCell(own->mixed, [&](int x, int y, int z, int c) {
                const std::uint8_t s = own->signs[c];
                values = {double(k.v[x][y][z]),         double(k.v[x + 1][y][z]),     double(k.v[x + 1][y][z + 1]),
                          double(k.v[x][y][z + 1]),     double(k.v[x][y + 1][z]),     double(k.v[x + 1][y + 1][z]),
                          double(k.v[x + 1][y + 1][z + 1]), double(k.v[x][y + 1][z + 1])};
                const std::size_t count = vtm::computeCellPoints(points, values, s, isoValue);
                const openvdb::Vec3d xyz = o.offsetBy(x, y, z).asVec3d();
                for (std::size_t i = 0; i < count; ++i) {
                    openvdb::Vec3d p = points[i];
                    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) unsupported = true;
                    p += xyz;
                    p += shift;  // VolumeToMesh's transform (scale 1, translation -origin): p * 1 + t, exactly
                    *vertex++ = Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2]));
                }
                // The quads of the cell's edges from its corner 0 along +x, +y, +z.
                const std::uint8_t original = vtm::computeSignFlags(
                    std::array<float, 8>{float(values[0]), float(values[1]), float(values[2]), float(values[3]),
                                         float(values[4]), float(values[5]), float(values[6]), float(values[7])},
                    isoF);
                const bool in0 = original & 1u;
                const bool inside = invert ? !in0 : in0;
                const std::uint32_t v0 = std::uint32_t(firstPoint[b] + own->firstPoint[c]);
                std::uint8_t n1, n2, n3;
                if (in0 != bool(original & 2u)) {
                    const std::uint32_t a = cellAt(x, y - 1, z, n1), bb = cellAt(x, y - 1, z - 1, n2), cc = cellAt(x, y, z - 1, n3);
                    addQuad({v0 + groupOffset(s, 1), a + groupOffset(n1, 5), bb + groupOffset(n2, 7), cc + groupOffset(n3, 3)}, inside);
                }
                if (in0 != bool(original & 16u)) {
                    const std::uint32_t a = cellAt(x, y, z - 1, n1), bb = cellAt(x - 1, y, z - 1, n2), cc = cellAt(x - 1, y, z, n3);
                    addQuad({v0 + groupOffset(s, 9), a + groupOffset(n1, 12), bb + groupOffset(n2, 11), cc + groupOffset(n3, 10)}, inside);
                }
                if (in0 != bool(original & 8u)) {
                    const std::uint32_t a = cellAt(x, y - 1, z, n1), bb = cellAt(x - 1, y - 1, z, n2), cc = cellAt(x - 1, y, z, n3);
                    addQuad({v0 + groupOffset(s, 4), a + groupOffset(n1, 8), bb + groupOffset(n2, 6), cc + groupOffset(n3, 2)}, !inside);
                }
            });
        }
    });
    if (unsupported) return std::nullopt;
    return mesh;
}

}  // namespace aniso
