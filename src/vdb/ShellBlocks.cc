#include "vdb/ShellBlocks.h"

#include <openvdb/tools/Morphology.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <utility>

namespace aniso {

namespace {

using openvdb::Coord;
using openvdb::Vec3d;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafDim = 8;

/// One thread's padded block: D = 8 + 2 pad voxels a side around a leaf, x-major with z
/// fastest (index (x D + y) D + z, the order of a leaf's offsets), block voxel (pad, pad, pad)
/// the leaf's origin.
class Block {
public:
    explicit Block(int pad)
        : mPad(pad), mD(kLeafDim + 2 * pad), mN(std::size_t(mD) * mD * mD), mClosest(mN, kUnreached), mReached(mN),
          mA(mN), mB(mN) {
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz)
                    if (dx || dy || dz) mNeighbour[mNeighbours++] = (dx * mD + dy) * mD + dz;
    }

    /// Loads the seeds of the leaves the block meets; returns how many there are.
    template <typename FindSeeds>
    std::size_t load(const Coord& leafOrigin, FindSeeds&& findSeeds) {
        clear();
        mLow = leafOrigin.offsetBy(-mPad);
        const openvdb::CoordBBox block(mLow, mLow.offsetBy(mD - 1));
        const Coord first = block.min() >> 3, last = block.max() >> 3;
        for (int cx = first.x(); cx <= last.x(); ++cx)
            for (int cy = first.y(); cy <= last.y(); ++cy)
                for (int cz = first.z(); cz <= last.z(); ++cz) {
                    const SeedLeaf* s = findSeeds(Coord(cx, cy, cz));
                    if (!s || s->on.isOff()) continue;
                    openvdb::CoordBBox overlap(s->origin, s->origin.offsetBy(kLeafDim - 1));
                    overlap.intersect(block);
                    loadOverlap(*s, overlap.min() - s->origin, overlap.max() - s->origin);
                }
        return mWritten.size();
    }

    /// Shell k (1 .. pad): the voxels of the block shrunk by k that no closest point reached
    /// take their neighbours' nearest. Returns whether any was reached within 1 voxel of the
    /// leaf (then the frontier's dilation meets the leaf), and in `any` whether any was reached.
    bool shell(int k, const Coord& localOrigin, double reachSquared, bool& any) {
        dilateReached(k);
        mFound.clear();
        const int lo = k, hi = mD - k;
        for (int x = lo; x < hi; ++x)
            for (int y = lo; y < hi; ++y) {
                const std::size_t row = index(x, y, 0);
                for (int z = lo; z < hi; ++z) {
                    const std::size_t i = row + std::size_t(z);
                    if (!mA[i] || mReached[i]) continue;
                    const Vec3d p(double(std::int64_t(mLow.x()) + x - localOrigin.x()),
                                  double(std::int64_t(mLow.y()) + y - localOrigin.y()),
                                  double(std::int64_t(mLow.z()) + z - localOrigin.z()));
                    const int winner = nearestNeighbour(i, p, reachSquared);
                    if (winner >= 0) mFound.emplace_back(i, mClosest[std::size_t(winner)]);
                }
            }
        bool nearLeaf = false;
        for (const auto& [i, q] : mFound) {
            set(i, q);
            nearLeaf = nearLeaf || withinOneOfLeaf(i);
        }
        any = !mFound.empty();
        return nearLeaf;
    }

    /// Whether a seed lies within 1 voxel of the leaf.
    bool seedNearLeaf() const {
        const int lo = mPad - 1, hi = mD - mPad + 1;
        for (int x = lo; x < hi; ++x)
            for (int y = lo; y < hi; ++y) {
                const std::size_t row = index(x, y, 0);
                for (int z = lo; z < hi; ++z)
                    if (mReached[row + std::size_t(z)]) return true;
            }
        return false;
    }

    /// The leaf's reached voxels and their closest points.
    void leafValues(ShellLeafValues& out) const {
        out.reached.setOff();
        for (int x = 0; x < kLeafDim; ++x)
            for (int y = 0; y < kLeafDim; ++y)
                for (int z = 0; z < kLeafDim; ++z) {
                    const std::size_t i = index(x + mPad, y + mPad, z + mPad);
                    if (!mReached[i]) continue;
                    const openvdb::Index o = openvdb::Index((x << 6) | (y << 3) | z);
                    out.reached.setOn(o);
                    out.closest[o] = mClosest[i];
                }
    }

private:
    /// The closest point of a voxel no point reached: so far that its squared distance (about
    /// 1e60 voxels^2) is never below `reachSquared`, so the scan needs no test of `mReached`.
    static constexpr float kFar = 1e30f;
    inline static const openvdb::Vec3s kUnreached{kFar, kFar, kFar};

    std::size_t index(int x, int y, int z) const { return (std::size_t(x) * mD + std::size_t(y)) * mD + std::size_t(z); }

    void set(std::size_t i, const openvdb::Vec3s& q) {
        mReached[i] = 1;
        mClosest[i] = q;
        mWritten.push_back(std::uint32_t(i));
    }

    /// Undoes the previous leaf's writes (instead of clearing the whole block).
    void clear() {
        for (const std::uint32_t i : mWritten) {
            mReached[i] = 0;
            mClosest[i] = kUnreached;
        }
        mWritten.clear();
    }

    /// Copies the seeds of `s` in its local box [lo, hi] (offsets 0 .. 7 in the leaf) into the
    /// block: the leaf mask's 64-bit word x holds (y, z) at bit 8 y + z, so each x of the box
    /// is one word masked to the box's rows and columns, visited bit by bit.
    void loadOverlap(const SeedLeaf& s, const Coord& lo, const Coord& hi) {
        std::uint64_t yz = 0;
        const std::uint64_t zBits = ((std::uint64_t(2) << hi.z()) - 1) & ~((std::uint64_t(1) << lo.z()) - 1);
        for (int y = lo.y(); y <= hi.y(); ++y) yz |= zBits << (8 * y);
        const Coord shift = s.origin - mLow;
        for (int x = lo.x(); x <= hi.x(); ++x) {
            std::uint64_t word = s.on.template getWord<std::uint64_t>(openvdb::Index(x)) & yz;
            while (word) {
                const int bit = __builtin_ctzll(word);
                word &= word - 1;
                const openvdb::Index o = openvdb::Index((x << 6) | bit);
                set(index(x + shift.x(), (bit >> 3) + shift.y(), (bit & 7) + shift.z()), s.closest[o]);
            }
        }
    }

    /// The block index of the nearest of voxel i's 26 neighbours' closest points to `p` (squared
    /// distance in double, strictly below `reachSquared`, ties to the first neighbour), or -1.
    /// Branch-free: unreached neighbours hold kUnreached, which never wins.
    int nearestNeighbour(std::size_t i, const Vec3d& p, double reachSquared) const {
        double best = reachSquared;
        int winner = -1;
        const openvdb::Vec3s* c = mClosest.data() + i;
        for (int n = 0; n < 26; ++n) {
            const openvdb::Vec3s& q = c[mNeighbour[n]];
            const double ex = p[0] - double(q[0]), ey = p[1] - double(q[1]), ez = p[2] - double(q[2]);
            const double d2 = ex * ex + ey * ey + ez * ez;
            const bool nearer = d2 < best;
            best = nearer ? d2 : best;
            winner = nearer ? n : winner;
        }
        return winner < 0 ? -1 : int(std::ptrdiff_t(i) + mNeighbour[std::size_t(winner)]);
    }

    bool withinOneOfLeaf(std::size_t i) const {
        const int z = int(i % mD), y = int(i / mD % mD), x = int(i / (std::size_t(mD) * mD));
        const int lo = mPad - 1, hi = mD - mPad + 1;
        return x >= lo && x < hi && y >= lo && y < hi && z >= lo && z < hi;
    }

    /// mA = the reached voxels dilated by one (26 neighbours), on the block shrunk by k.
    void dilateReached(int k) {
        const int lo = k, hi = mD - k;
        const std::ptrdiff_t dy = mD, dx = std::ptrdiff_t(mD) * mD;
        const std::uint8_t* r = mReached.data();
        std::uint8_t* a = mA.data();
        std::uint8_t* b = mB.data();
        for (int x = lo - 1; x < hi + 1; ++x)  // along z
            for (int y = lo - 1; y < hi + 1; ++y) {
                const std::size_t row = index(x, y, 0);
                for (int z = lo; z < hi; ++z) b[row + z] = r[row + z - 1] | r[row + z] | r[row + z + 1];
            }
        for (int x = lo - 1; x < hi + 1; ++x)  // along y
            for (int y = lo; y < hi; ++y) {
                const std::size_t row = index(x, y, 0);
                for (int z = lo; z < hi; ++z) a[row + z] = b[row + z - dy] | b[row + z] | b[row + z + dy];
            }
        for (int x = lo; x < hi; ++x)  // along x
            for (int y = lo; y < hi; ++y) {
                const std::size_t row = index(x, y, 0);
                for (int z = lo; z < hi; ++z) b[row + z] = a[row + z - dx] | a[row + z] | a[row + z + dx];
            }
        std::swap(mA, mB);
    }

    int mPad, mD;
    std::size_t mN;
    Coord mLow;  ///< global index coordinates of block voxel (0, 0, 0)
    std::vector<openvdb::Vec3s> mClosest;
    std::vector<std::uint8_t> mReached, mA, mB;
    std::array<std::ptrdiff_t, 26> mNeighbour{};
    int mNeighbours = 0;
    std::vector<std::pair<std::size_t, openvdb::Vec3s>> mFound;
    std::vector<std::uint32_t> mWritten;  ///< block voxels set since the last clear()
};

}  // namespace

std::vector<std::unique_ptr<FloatLeaf>> shellLeaves(
    const std::vector<std::unique_ptr<SeedLeaf>>& seeds, int shells, double reachSquared, const Coord& localOrigin,
    const std::function<std::unique_ptr<FloatLeaf>(const Coord&, const ShellLeafValues&)>& leaf) {
    std::vector<std::unique_ptr<FloatLeaf>> out;
    if (seeds.empty()) return out;
    // The seed leaves by coarse coordinate (one a leaf), and the leaves the shells can reach:
    // those within `shells` voxels, i.e. ceil(shells / 8) leaves, of a seed leaf.
    openvdb::Int32Tree index(-1);
    {
        openvdb::tree::ValueAccessor<openvdb::Int32Tree> acc(index);
        for (std::size_t g = 0; g < seeds.size(); ++g) acc.setValueOn(seeds[g]->origin >> 3, std::int32_t(g));
    }
    openvdb::MaskTree reach(index, false, openvdb::TopologyCopy());
    openvdb::tools::dilateActiveValues(reach, (shells + kLeafDim - 1) / kLeafDim, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    std::vector<Coord> origins;
    origins.reserve(std::size_t(reach.activeVoxelCount()));
    for (auto it = reach.cbeginValueOn(); it; ++it) {
        const Coord c = it.getCoord();
        origins.emplace_back(c.x() * kLeafDim, c.y() * kLeafDim, c.z() * kLeafDim);
    }

    std::vector<std::unique_ptr<FloatLeaf>> leaves(origins.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, origins.size()), [&](const tbb::blocked_range<std::size_t>& r) {
        Block block(shells);
        openvdb::tree::ValueAccessor<const openvdb::Int32Tree> acc(index);
        const auto findSeeds = [&](const Coord& c) -> const SeedLeaf* {
            const std::int32_t g = acc.getValue(c);
            return g >= 0 ? seeds[std::size_t(g)].get() : nullptr;
        };
        auto values = std::make_unique<ShellLeafValues>();
        for (std::size_t n = r.begin(); n != r.end(); ++n) {
            const Coord& o = origins[n];
            const SeedLeaf* own = findSeeds(o >> 3);
            if (block.load(o, findSeeds) == 0 && !own) continue;
            bool touched = own != nullptr || block.seedNearLeaf();
            for (int k = 1; k <= shells; ++k) {
                bool any = false;
                const bool near = block.shell(k, localOrigin, reachSquared, any);
                if (k < shells) touched = touched || near;
                if (!any) break;
            }
            if (!touched) continue;
            block.leafValues(*values);
            values->seeds = own;
            leaves[n] = leaf(o, *values);
        }
    });
    for (auto& l : leaves)
        if (l) out.push_back(std::move(l));
    return out;
}

}  // namespace aniso
