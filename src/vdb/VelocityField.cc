#include "vdb/VelocityField.h"

#include "core/CpuFeatures.h"
#include "core/Errors.h"
#include "core/CubicSpline.h"
#include "vdb/LeafBuckets.h"
#include "vdb/ShepardRow.h"

#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numeric>
#include <string>
#include <tuple>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace aniso {

namespace {

using openvdb::Coord;
using IndexTree = openvdb::UInt32Tree;  ///< node -> its index in the node arrays
using MaskAccessor = openvdb::tree::ValueAccessor<openvdb::MaskTree>;
constexpr std::uint32_t kNoNode = 0xffffffffu;
constexpr int kLeafDim = 8;  // voxels along a leaf's axis (FloatTree and MaskTree leaves alike)

/// W_n and S_n of one node (see the header): the kernel-weighted sums, dimensionless and world
/// units per second.
/// Trivial (no initialisers: scratch arrays of them cost no memset); NodeSum{} is zero.
struct alignas(16) NodeSum {
    double w;
    double s[3];
};

/// The particles bucketed by node leaf (8^3 nodes, 8 s voxels wide: bucket floor(x / (8 s voxel)))
/// and within a bucket sorted by the bits of their position, then of their velocity: a total
/// order that does not depend on the order of the input arrays (particles equal in both are
/// interchangeable).
struct BucketedParticles {
    std::vector<Vec3d> position;  ///< world units
    std::vector<Vec3d> velocity;  ///< world units / s
    std::vector<Coord> bucket;    ///< occupied buckets, ascending (x, y, z)
    std::vector<std::uint32_t> start;  ///< first particle of each bucket, then the count

    /// The particles [first, second) of bucket b (empty when it has none).
    std::pair<std::uint32_t, std::uint32_t> run(const Coord& b) const {
        const auto it = std::lower_bound(bucket.begin(), bucket.end(), b, coordLess);
        if (it == bucket.end() || *it != b) return {0, 0};
        const std::size_t i = std::size_t(it - bucket.begin());
        return {start[i], start[i + 1]};
    }
    static bool coordLess(const Coord& a, const Coord& b) {
        return std::make_tuple(a.x(), a.y(), a.z()) < std::make_tuple(b.x(), b.y(), b.z());
    }
};

/// The order of a bucket's particles: by the bits of their position, then of their velocity.
bool bitsLess(const ParticleFrame& f, std::uint32_t a, std::uint32_t b) {
    std::uint64_t pa[3], pb[3];
    std::memcpy(pa, f.position[a].data(), sizeof pa);
    std::memcpy(pb, f.position[b].data(), sizeof pb);
    for (int k = 0; k < 3; ++k)
        if (pa[k] != pb[k]) return pa[k] < pb[k];
    std::uint32_t va[3], vb[3];
    std::memcpy(va, f.velocity[a].data(), sizeof va);
    std::memcpy(vb, f.velocity[b].data(), sizeof vb);
    for (int k = 0; k < 3; ++k)
        if (va[k] != vb[k]) return va[k] < vb[k];
    return false;
}

/// Buckets by a counting sort (LeafBuckets, a bucket one leaf), no global sort: only the
/// buckets (ascending) and the particles within each bucket are sorted.
BucketedParticles bucketedParticles(const ParticleFrame& f, double bucketWorld) {
    const std::size_t n = f.size();
    constexpr double kMaxBucket = double(1 << 27);  // bucket * 8 stays in the int range of Coord
    std::vector<Coord> bucketOf(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
            for (int a = 0; a < 3; ++a) {
                const double b = std::floor(f.position[i][a] / bucketWorld);
                if (!(std::fabs(b) < kMaxBucket))
                    throw UsageError("velocity interpolation: particle " + std::to_string(i) + " at " +
                                     std::to_string(f.position[i][a]) + " (axis " + std::to_string(a) +
                                     ") is not finite or beyond the VDB index range");
                bucketOf[i][a] = int(b);
            }
    });
    const LeafBuckets groups = bucketByLeaf(n, [&](std::size_t i) {
        const Coord c(bucketOf[i].x() * kLeafDim, bucketOf[i].y() * kLeafDim, bucketOf[i].z() * kLeafDim);
        return openvdb::CoordBBox(c, c);
    });
    std::vector<std::size_t> ascending(groups.leafCount());
    std::iota(ascending.begin(), ascending.end(), std::size_t(0));
    std::sort(ascending.begin(), ascending.end(), [&](std::size_t a, std::size_t b) {
        return BucketedParticles::coordLess(groups.leafOrigins[a], groups.leafOrigins[b]);
    });
    BucketedParticles p;
    p.position.resize(n);
    p.velocity.resize(n);
    p.bucket.resize(ascending.size());
    p.start.assign(ascending.size() + 1, 0);
    for (std::size_t k = 0; k < ascending.size(); ++k) {
        const std::size_t g = ascending[k];
        const Coord& o = groups.leafOrigins[g];
        p.bucket[k] = Coord(o.x() / kLeafDim, o.y() / kLeafDim, o.z() / kLeafDim);
        p.start[k + 1] = p.start[k] + std::uint32_t(groups.start[g + 1] - groups.start[g]);
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ascending.size()), [&](const tbb::blocked_range<std::size_t>& r) {
        std::vector<std::uint32_t> order;
        for (std::size_t k = r.begin(); k < r.end(); ++k) {
            const std::size_t g = ascending[k];
            order.assign(groups.items.begin() + std::ptrdiff_t(groups.start[g]),
                         groups.items.begin() + std::ptrdiff_t(groups.start[g + 1]));
            std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return bitsLess(f, a, b); });
            for (std::size_t i = 0; i < order.size(); ++i) {
                p.position[p.start[k] + i] = f.position[order[i]];
                p.velocity[p.start[k] + i] = f.velocity[order[i]].cast<double>();
            }
        }
    });
    return p;
}

/// The node cell of a point and its place in it: x / (s voxel) = cell + t, t in [0, 1).
struct CellPoint {
    Coord cell;
    double t[3];
};

/// std::floor(u) for |u| < 2^62, but by a truncation (std::floor is a call without SSE4.1); +0
/// for -0 (t = u - c is then -0, made +0 in cellPoint: the bits of std::floor's u - c, never -0).
inline double floorOf(double u) {
    const double c = double(std::int64_t(u));
    return c > u ? c - 1 : c;
}

/// The lattice cell of the vertex at world position origin + x (in double: exact far out).
CellPoint cellPoint(const Vec3f& x, const Eigen::Vector3d& origin, double nodeSpacingWorld) {
    CellPoint p;
    for (int a = 0; a < 3; ++a) {
        const double u = (origin[a] + double(x[a])) / nodeSpacingWorld, c = floorOf(u);
        p.cell[a] = int(c);
        p.t[a] = (u - c) + 0.0;
    }
    return p;
}

/// Sets the nodes rowStart + (0, 0, z) for the bits z of `bits` (rowStart.z a multiple of 8: one leaf's row).
void setNodeRow(MaskAccessor& nodes, const Coord& rowStart, unsigned bits) {
    if (!bits) return;
    openvdb::MaskTree::LeafNodeType* leaf = nodes.touchLeaf(rowStart);
    leaf->getValueMask().template getWord<openvdb::Index64>(rowStart.x() & 7) |= std::uint64_t(bits) << (8 * (rowStart.y() & 7));
}

/// Sets in `nodes` the corners of the marked cells of a block of n^3 cells (n <= 8) whose first
/// cell is `lo`; bit z of cells[x][y] marks cell lo + (x, y, z). Row by row: the corners on row
/// (x, y) are the cells of rows (x, y), (x - 1, y), (x, y - 1), (x - 1, y - 1) and their +z
/// neighbours, set a leaf's row (8 nodes) at a time.
void addCornerNodes(const Coord& lo, int n, const std::uint8_t (&cells)[kLeafDim][kLeafDim], MaskAccessor& nodes) {
    const int zLocal = lo.z() & (kLeafDim - 1);
    for (int x = 0; x <= n; ++x)
        for (int y = 0; y <= n; ++y) {
            unsigned m = 0;
            for (int cx = std::max(0, x - 1); cx <= std::min(x, n - 1); ++cx)
                for (int cy = std::max(0, y - 1); cy <= std::min(y, n - 1); ++cy) m |= cells[cx][cy];
            if (!m) continue;
            const unsigned row = (m | (m << 1)) << zLocal;  // bit zLocal + z: node lo.z + z, at most 16 bits
            const Coord c = lo.offsetBy(x, y, 0), start(c.x(), c.y(), c.z() & ~(kLeafDim - 1));
            setNodeRow(nodes, start, row & 0xffu);
            setNodeRow(nodes, start.offsetBy(0, 0, kLeafDim), row >> 8);
        }
}

/// The cells (relative to the leaf's first cell, `log2Spacing` bits shifted out) of the active
/// voxels of a leaf whose value mask is `mask`: bit z of cells[x][y] for cell (x, y, z). The
/// leaf's origin is a multiple of 8, so voxel v of an axis is in cell v >> log2Spacing (0 from 3 up).
template <class Mask>
void activeCells(const Mask& mask, int log2Spacing, std::uint8_t (&cells)[kLeafDim][kLeafDim]) {
    const int shift = std::min(log2Spacing, 3);
    for (int x = 0; x < kLeafDim; ++x) {
        std::uint64_t word = mask.template getWord<openvdb::Index64>(x);  // bit 8 y + z
        if (!word) continue;
        for (int level = 0; level < shift; ++level) {  // in every byte at once: bit z -> bit z / 2
            word = (word | (word >> 1)) & 0x5555555555555555ull;
            word = (word | (word >> 1)) & 0x3333333333333333ull;
            word = (word | (word >> 2)) & 0x0f0f0f0f0f0f0f0full;
        }
        for (int y = 0; y < kLeafDim; ++y) cells[x >> shift][y >> shift] |= std::uint8_t(word >> (8 * y));
    }
}

/// The nodes every sample needs: the 8 corners of the node cell of each active voxel of `band`
/// and of each vertex. A union of per-thread trees: the same set for any thread count.
openvdb::MaskTree::Ptr neededNodes(const openvdb::FloatTree* band, const std::vector<Vec3f>& vertices,
                                   const Eigen::Vector3d& origin, int log2Spacing,
                              double nodeSpacingWorld) {
    tbb::enumerable_thread_specific<openvdb::MaskTree> local;
    if (band) {
        openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(*band);
        leaves.foreach([&](const openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
            MaskAccessor nodes(local.local());
            const Coord o = leaf.origin(), lo(o.x() >> log2Spacing, o.y() >> log2Spacing, o.z() >> log2Spacing);
            const int n = ((o.x() + kLeafDim - 1) >> log2Spacing) - lo.x() + 1;
            std::uint8_t cells[kLeafDim][kLeafDim] = {};
            activeCells(leaf.getValueMask(), log2Spacing, cells);
            addCornerNodes(lo, n, cells, nodes);
        });
    }
    if (!vertices.empty()) {
        tbb::enumerable_thread_specific<openvdb::MaskTree> vertexCells;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertices.size(), 4096),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              MaskAccessor cells(vertexCells.local());
                              for (std::size_t i = r.begin(); i < r.end(); ++i)
                                  cells.setValueOn(cellPoint(vertices[i], origin, nodeSpacingWorld).cell);
                          });
        openvdb::MaskTree all;
        for (auto& t : vertexCells) all.merge(t);  // the union, the nodes moved rather than copied
        openvdb::tree::LeafManager<const openvdb::MaskTree> leaves(all);
        leaves.foreach([&](const openvdb::MaskTree::LeafNodeType& leaf, std::size_t) {
            MaskAccessor nodes(local.local());
            std::uint8_t cells[kLeafDim][kLeafDim] = {};
            activeCells(leaf.getValueMask(), 0, cells);
            addCornerNodes(leaf.origin(), kLeafDim, cells, nodes);
        });
    }
    auto nodes = std::make_shared<openvdb::MaskTree>();
    for (auto& t : local) nodes->merge(t);
    return nodes;
}

/// The nodes of `mask`, indexed in leaf order, with their sums.
struct NodeLattice {
    explicit NodeLattice(const openvdb::MaskTree& mask) : index(mask, kNoNode, openvdb::TopologyCopy()) {}
    IndexTree index;
    std::vector<NodeSum> sums;
};

/// floor(t), or one more, for t in (-2^20, 2^20) (a truncation: std::floor is a call without SSE4.1);
/// ceilWide: ceil(t) or one less. Node ranges from them are never too narrow.
inline int floorWide(double t) { return int(t + 1048576.0) - 1048576; }
inline int ceilWide(double t) { return -floorWide(-t); }

/// The fastest version of velocity::addShepardParticle on this processor (the same bits).
using ShepardParticleKernel = void (*)(const velocity::LeafParticle&, const std::uint64_t*, velocity::LeafSums);
ShepardParticleKernel shepardParticleKernel() {
#if defined(ANISO_HAVE_AVX2_SHEPARD)
    if (cpuRunsAvx2()) return &velocity::addShepardParticleAvx2;
#endif
    return &velocity::addShepardParticle;
}

/// Numbers the nodes of `lattice` and sums the particles within h of each: leaf by leaf, each
/// particle of the leaf's and the neighbouring buckets adds its kernel to the active nodes within
/// h (in node units relative to the leaf: exact far from the origin). A node's sum runs over the
/// buckets in a fixed order and the particles in bucket order.
void sumNodes(NodeLattice& lattice, const BucketedParticles& p, double h, double nodeSpacingWorld) {
    openvdb::tree::LeafManager<IndexTree> leaves(lattice.index);
    std::vector<std::uint32_t> first(leaves.leafCount() + 1, 0);
    for (std::size_t l = 0; l < leaves.leafCount(); ++l) first[l + 1] = first[l] + leaves.leaf(l).onVoxelCount();
    lattice.sums.resize(first.back());
    const double hn = h / nodeSpacingWorld, hn2 = hn * hn, perNode = 1.0 / nodeSpacingWorld;  // h in node spacings
    const bool exactInverse = velocity::hasExactInverse(hn);  // at the defaults hn = 4
    const double invHn = 1.0 / hn;
    const int reach = std::max(1, int(std::ceil(hn / kLeafDim)));  // buckets on each side
    auto* const addParticle = shepardParticleKernel();
    leaves.foreach([&](IndexTree::LeafNodeType& leaf, std::size_t l) {
        const Coord o = leaf.origin(), b(o.x() >> 3, o.y() >> 3, o.z() >> 3);
        std::uint64_t words[kLeafDim];  // active nodes: bit 8 y + z of word x
        for (int x = 0; x < kLeafDim; ++x) words[x] = leaf.getValueMask().template getWord<openvdb::Index64>(x);
        alignas(32) double w[512], sx[512], sy[512], sz[512];  // node 64 x + 8 y + z
        std::fill(w, w + 512, 0.0);
        std::fill(sx, sx + 512, 0.0);
        std::fill(sy, sy + 512, 0.0);
        std::fill(sz, sz + 512, 0.0);
        const velocity::LeafSums sums{w, {sx, sy, sz}};
        for (int bx = -reach; bx <= reach; ++bx)
            for (int by = -reach; by <= reach; ++by)
                for (int bz = -reach; bz <= reach; ++bz) {
                    const auto [begin, end] = p.run(b.offsetBy(bx, by, bz));
                    for (std::uint32_t j = begin; j < end; ++j) {
                        double u[3];
                        int lo[3], hi[3];
                        bool misses = false;
                        for (int a = 0; a < 3 && !misses; ++a) {
                            u[a] = p.position[j][a] * perNode - o[a];
                            misses = !(u[a] > -hn && u[a] < kLeafDim - 1 + hn);
                            if (misses) break;
                            lo[a] = std::max(0, ceilWide(std::max(u[a] - hn, -1.0)));
                            hi[a] = std::min(kLeafDim - 1, floorWide(std::min(u[a] + hn, double(kLeafDim))));
                            misses = lo[a] > hi[a];
                        }
                        if (misses) continue;
                        const velocity::LeafParticle particle{{u[0], u[1], u[2]},
                                                              {lo[0], lo[1]},
                                                              {hi[0], hi[1]},
                                                              ((2u << hi[2]) - 1u) & ~((1u << lo[2]) - 1u),
                                                              hn, hn2, invHn, exactInverse, p.velocity[j].data()};
                        addParticle(particle, words, sums);
                    }
                }
        std::uint32_t i = first[l];  // the active nodes in leaf order (ascending offset)
        std::uint32_t* const indices = leaf.buffer().data();
        for (int x = 0; x < kLeafDim; ++x)
            for (std::uint64_t word = words[x]; word; word &= word - 1, ++i) {
                const int n = 64 * x + __builtin_ctzll(word);
                indices[n] = i;
                lattice.sums[i] = NodeSum{w[n], {sx[n], sy[n], sz[n]}};
            }
    });
}

/// (1 - t) a + t b, sum by sum: one step of the trilinear interpolation.
/// SSE2: the same operations two sums at a time.
inline NodeSum lerp(const NodeSum& a, const NodeSum& b, double t) {
    NodeSum r;
#if defined(__SSE2__)
    const __m128d ta = _mm_set1_pd(1 - t), tb = _mm_set1_pd(t);
    _mm_store_pd(&r.w, _mm_add_pd(_mm_mul_pd(ta, _mm_load_pd(&a.w)), _mm_mul_pd(tb, _mm_load_pd(&b.w))));
    _mm_store_pd(r.s + 1, _mm_add_pd(_mm_mul_pd(ta, _mm_load_pd(a.s + 1)), _mm_mul_pd(tb, _mm_load_pd(b.s + 1))));
#else
    r.w = (1 - t) * a.w + t * b.w;
    for (int k = 0; k < 3; ++k) r.s[k] = (1 - t) * a.s[k] + t * b.s[k];
#endif
    return r;
}

/// lerp where t may be 0 (half the voxels at s = 2): a itself, the bits of lerp(a, b, 0) = 1 a + 0 b
/// since no sum is -0 (sums start at +0; their magnitudes, and so the lerps', stay far above the
/// subnormals: products of weights >= 2^-158 and float velocities).
inline NodeSum lerpFrom(const NodeSum& a, const NodeSum& b, double t) { return t == 0 ? a : lerp(a, b, t); }

/// v = S / W of interpolated sums; zero where W is (no particle within reach of any node).
/// SSE2: two of the divisions (and roundings to float) at once, the same bits.
inline Vec3f ratio(const NodeSum& n) {
    if (!(n.w > 0)) return Vec3f::Zero();
#if defined(__SSE2__)
    alignas(16) float xy[4];
    _mm_store_ps(xy, _mm_cvtpd_ps(_mm_div_pd(_mm_loadu_pd(n.s), _mm_set1_pd(n.w))));
    return Vec3f(xy[0], xy[1], float(n.s[2] / n.w));
#else
    return Vec3f(float(n.s[0] / n.w), float(n.s[1] / n.w), float(n.s[2] / n.w));
#endif
}

const NodeSum kNoSum{};

/// The sums of node c (zero for a node the lattice does not hold).
const NodeSum& nodeSum(const NodeLattice& lattice, openvdb::tree::ValueAccessor<const IndexTree>& index, const Coord& c) {
    const std::uint32_t i = index.getValue(c);
    return i == kNoNode ? kNoSum : lattice.sums[i];
}

/// Per voxel of a leaf along one axis: its node cell (relative to the leaf's first node) and t.
struct AxisPlace {
    int cell[kLeafDim];
    double t[kLeafDim];
};

AxisPlace axisPlace(int origin, int log2Spacing) {
    AxisPlace p;
    const int first = origin >> log2Spacing, spacing = 1 << log2Spacing;
    for (int v = 0; v < kLeafDim; ++v) {
        p.cell[v] = ((origin + v) >> log2Spacing) - first;
        p.t[v] = double((origin + v) & (spacing - 1)) / spacing;
    }
    return p;
}

/// `v` on the band: leaf by leaf, the leaf's m^3 nodes looked up once, then interpolated along
/// z, y and x in turn (the order sampleVertices uses).
openvdb::Vec3SGrid::Ptr sampleBand(const NodeLattice& lattice, const openvdb::FloatGrid& band, int log2Spacing) {
    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    v->setTransform(band.transform().copy());
    v->setName("v");
    v->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    v->tree().topologyUnion(band.tree());
    openvdb::tree::LeafManager<openvdb::Vec3STree> leaves(v->tree());
    leaves.foreach([&](openvdb::Vec3STree::LeafNodeType& leaf, std::size_t) {
        openvdb::tree::ValueAccessor<const IndexTree> index(lattice.index);
        const Coord o = leaf.origin(), lo(o.x() >> log2Spacing, o.y() >> log2Spacing, o.z() >> log2Spacing);
        const int m = ((o.x() + kLeafDim - 1) >> log2Spacing) - lo.x() + 2;  // nodes per axis, <= 9
        const AxisPlace px = axisPlace(o.x(), log2Spacing), py = axisPlace(o.y(), log2Spacing),
                        pz = axisPlace(o.z(), log2Spacing);
        // Only what the active voxels need: the columns (y, z) holding one (bit 8 y + z), their node rows.
        std::uint64_t words[kLeafDim], columns = 0;  // active voxels: bit 8 y + z of word x
        bool nodeX[kLeafDim + 1] = {}, nodeY[kLeafDim + 1] = {};
        for (int x = 0; x < kLeafDim; ++x) {
            words[x] = leaf.getValueMask().template getWord<openvdb::Index64>(x);
            if (!words[x]) continue;
            columns |= words[x];
            nodeX[px.cell[x]] = nodeX[px.cell[x] + 1] = true;
        }
        for (int y = 0; y < kLeafDim; ++y)
            if ((columns >> (8 * y)) & 0xffu) nodeY[py.cell[y]] = nodeY[py.cell[y] + 1] = true;
        NodeSum alongZ[kLeafDim + 1][kLeafDim + 1][kLeafDim];  // [node x][node y][voxel z]
        for (int x = 0; x < m; ++x)
            for (int y = 0; y < m && nodeX[x]; ++y) {
                if (!nodeY[y]) continue;
                const NodeSum* row[kLeafDim + 1];
                for (int z = 0; z < m; ++z) row[z] = &nodeSum(lattice, index, lo.offsetBy(x, y, z));
                for (int z = 0; z < kLeafDim; ++z) alongZ[x][y][z] = lerpFrom(*row[pz.cell[z]], *row[pz.cell[z] + 1], pz.t[z]);
            }
        NodeSum alongY[kLeafDim + 1][kLeafDim][kLeafDim];  // [node x][voxel y][voxel z]
        for (int x = 0; x < m; ++x) {
            if (!nodeX[x]) continue;
            for (std::uint64_t c = columns; c; c &= c - 1) {
                const int n = __builtin_ctzll(c), y = n >> 3, z = n & 7;
                alongY[x][y][z] = lerpFrom(alongZ[x][py.cell[y]][z], alongZ[x][py.cell[y] + 1][z], py.t[y]);
            }
        }
        openvdb::Vec3s* const out = leaf.buffer().data();
        for (int x = 0; x < kLeafDim; ++x)
            for (std::uint64_t voxels = words[x]; voxels; voxels &= voxels - 1) {
                const int n = __builtin_ctzll(voxels), y = n >> 3, z = n & 7;
                const Vec3f u = ratio(lerpFrom(alongY[px.cell[x]][y][z], alongY[px.cell[x] + 1][y][z], px.t[x]));
                out[64 * x + n] = openvdb::Vec3s(u.x(), u.y(), u.z());
            }
    });
    return v;
}

/// The sums of the 8 nodes c + (x, y, z), at 4 x + 2 y + z: from the leaf's values directly when
/// the 8 lie in one leaf (7 cells in 8 along each axis), else node by node.
void cornerSums(const NodeLattice& lattice, openvdb::tree::ValueAccessor<const IndexTree>& index, const Coord& c,
                const NodeSum* corner[8]) {
    if ((c.x() & 7) != 7 && (c.y() & 7) != 7 && (c.z() & 7) != 7) {
        if (const IndexTree::LeafNodeType* leaf = index.probeConstLeaf(c)) {
            const std::uint32_t* values = leaf->buffer().data();
            const int first = 64 * (c.x() & 7) + 8 * (c.y() & 7) + (c.z() & 7);
            for (int d = 0; d < 8; ++d) {
                const std::uint32_t i = values[first + 64 * (d >> 2) + 8 * ((d >> 1) & 1) + (d & 1)];
                corner[d] = i == kNoNode ? &kNoSum : &lattice.sums[i];
            }
            return;
        }
    }
    for (int d = 0; d < 8; ++d) corner[d] = &nodeSum(lattice, index, c.offsetBy(d >> 2, (d >> 1) & 1, d & 1));
}

std::vector<Vec3f> sampleVertices(const NodeLattice& lattice, const std::vector<Vec3f>& vertices,
                                  const Eigen::Vector3d& origin, double nodeSpacingWorld) {
    std::vector<Vec3f> out(vertices.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertices.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
        openvdb::tree::ValueAccessor<const IndexTree> index(lattice.index);
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
            const CellPoint p = cellPoint(vertices[i], origin, nodeSpacingWorld);
            const NodeSum* corner[8];  // node cell + (x, y, z) at 4 x + 2 y + z
            cornerSums(lattice, index, p.cell, corner);
            NodeSum alongZ[2][2], alongY[2];
            for (int x = 0; x < 2; ++x)
                for (int y = 0; y < 2; ++y) alongZ[x][y] = lerp(*corner[4 * x + 2 * y], *corner[4 * x + 2 * y + 1], p.t[2]);
            for (int x = 0; x < 2; ++x) alongY[x] = lerp(alongZ[x][0], alongZ[x][1], p.t[1]);
            out[i] = ratio(lerp(alongY[0], alongY[1], p.t[0]));
        }
    });
    return out;
}

}  // namespace

int velocityNodeSpacing(const VelocitySampling& s) {
    if (!(s.kernelRadius > 0) || !(s.voxelSize > 0) || !std::isfinite(s.kernelRadius) || !std::isfinite(s.voxelSize))
        throw UsageError("velocity interpolation needs a positive kernel radius and voxel size, got h = " +
                         std::to_string(s.kernelRadius) + ", voxel = " + std::to_string(s.voxelSize));
    if (s.nodeSpacingVoxels != 0) {
        if (s.nodeSpacingVoxels < 1 || s.nodeSpacingVoxels > (1 << 20) || (s.nodeSpacingVoxels & (s.nodeSpacingVoxels - 1)))
            throw UsageError("velocity node spacing must be a power of two from 1 to 2^20 voxels, got " +
                             std::to_string(s.nodeSpacingVoxels));
        return s.nodeSpacingVoxels;
    }
    int spacing = 1;
    while (spacing < (1 << 20) && 2.0 * spacing * 4.0 * s.voxelSize <= s.kernelRadius) spacing *= 2;
    return spacing;
}

SurfaceVelocity interpolateVelocities(const ParticleFrame& frame, const VelocitySampling& sampling,
                                      const openvdb::FloatGrid* band, const std::vector<Vec3f>& vertices,
                                      const Eigen::Vector3d& vertexOrigin) {
    if (frame.velocity.size() != frame.size())
        throw UsageError("velocity interpolation: " + std::to_string(frame.velocity.size()) + " velocities for " +
                         std::to_string(frame.size()) + " particles");
    const int spacing = velocityNodeSpacing(sampling);
    int log2Spacing = 0;
    while ((1 << log2Spacing) < spacing) ++log2Spacing;
    const double nodeSpacingWorld = spacing * sampling.voxelSize;

    const BucketedParticles particles = bucketedParticles(frame, kLeafDim * nodeSpacingWorld);
    NodeLattice lattice(*neededNodes(band ? &band->tree() : nullptr, vertices, vertexOrigin, log2Spacing, nodeSpacingWorld));
    sumNodes(lattice, particles, sampling.kernelRadius, nodeSpacingWorld);
    SurfaceVelocity out;
    if (band) out.band = sampleBand(lattice, *band, log2Spacing);
    out.vertices = sampleVertices(lattice, vertices, vertexOrigin, nodeSpacingWorld);
    return out;
}

}  // namespace aniso
