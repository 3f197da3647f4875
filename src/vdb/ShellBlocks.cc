#include "vdb/ShellBlocks.h"

#include "core/Errors.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

namespace aniso {

namespace {

using openvdb::Coord;
using openvdb::Vec3d;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafDim = 8;

/// One thread's padded block: D = 8 + 2 pad voxels a side around a leaf, block voxel
/// (pad, pad, pad) the leaf's origin. The reached voxels are bit rows along z (row x D + y, bit
/// z), so the dilation, the candidates and the neighbour masks are word operations; the closest
/// points are a dense array, index (x D + y) D + z, read only where a row's bit is set, held in
/// double (each one converted once, not once per candidate that reads it; the float values
/// convert exactly both ways, so the arithmetic and the output are those of float points).
class Block {
public:
    static constexpr int kMaxPad = (64 - kLeafDim) / 2;  ///< D <= 64: one word a row

    explicit Block(int pad)
        : mPad(pad), mD(kLeafDim + 2 * pad), mClosest(std::size_t(mD) * mD * mD), mRows(std::size_t(mD) * mD),
          mA(mRows.size()), mB(mRows.size()) {
        mFound.reserve(mClosest.size());
        // Neighbour t = 9 (dx + 1) + 3 (dy + 1) + (dz + 1): bit t of the 27-bit masks, the
        // dx, dy, dz order of the scan; t = 13 is the voxel itself.
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz)
                    mNeighbour[std::size_t(9 * (dx + 1) + 3 * (dy + 1) + dz + 1)] = (dx * mD + dy) * mD + dz;
    }

    /// Loads the seeds of the leaves the block meets; returns how many there are.
    template <typename FindSeeds>
    std::size_t load(const Coord& leafOrigin, FindSeeds&& findSeeds) {
        std::fill(mRows.begin(), mRows.end(), 0);
        mLow = leafOrigin.offsetBy(-mPad);
        const openvdb::CoordBBox block(mLow, mLow.offsetBy(mD - 1));
        std::size_t count = 0;
        const Coord first = block.min() >> 3, last = block.max() >> 3;
        for (int cx = first.x(); cx <= last.x(); ++cx)
            for (int cy = first.y(); cy <= last.y(); ++cy)
                for (int cz = first.z(); cz <= last.z(); ++cz) {
                    const SeedLeaf* s = findSeeds(Coord(cx, cy, cz));
                    if (!s || s->on.isOff()) continue;
                    openvdb::CoordBBox overlap(s->origin, s->origin.offsetBy(kLeafDim - 1));
                    overlap.intersect(block);
                    count += loadOverlap(*s, overlap.min() - s->origin, overlap.max() - s->origin);
                }
        return count;
    }

    /// Shell k (1 .. pad): the voxels of the block shrunk by k that no closest point reached
    /// take their neighbours' nearest. Returns whether any was reached within 1 voxel of the
    /// leaf (then the frontier's dilation meets the leaf), and in `any` whether any was reached.
    bool shell(int k, const Coord& localOrigin, double reachSquared, bool& any) {
        dilateReached(k);
        mFound.clear();
        const std::uint64_t inside = span(k, mD - 1 - k);
        const std::int64_t lowX = std::int64_t(mLow.x()) - localOrigin.x(),
                           lowY = std::int64_t(mLow.y()) - localOrigin.y(),
                           lowZ = std::int64_t(mLow.z()) - localOrigin.z();
        for (int x = k; x < mD - k; ++x)
            for (int y = k; y < mD - k; ++y) {
                const std::size_t row = rowIndex(x, y);
                std::uint64_t candidates = mA[row] & ~mRows[row] & inside;
                if (!candidates) continue;
                std::uint64_t around[9];  // the 9 rows (x + dx, y + dy), index 3 (dx + 1) + dy + 1
                for (int dx = 0; dx < 3; ++dx)
                    for (int dy = 0; dy < 3; ++dy) around[3 * dx + dy] = mRows[rowIndex(x + dx - 1, y + dy - 1)];
                const double px = double(lowX + x), py = double(lowY + y);
                while (candidates) {
                    const int z = __builtin_ctzll(candidates);
                    candidates &= candidates - 1;
                    const Vec3d p(px, py, double(lowZ + z));
                    const std::size_t i = row * std::size_t(mD) + std::size_t(z);
                    const int winner = nearestNeighbour(i, neighbourMask(around, z), p, reachSquared);
                    if (winner >= 0) mFound.push_back({i, mClosest[std::size_t(winner)]});
                }
            }
        bool nearLeaf = false;
        for (const Found& f : mFound) {
            mClosest[f.index] = f.closest;
            const int z = int(f.index % std::size_t(mD));
            const std::size_t row = f.index / std::size_t(mD);
            mRows[row] |= std::uint64_t(1) << z;
            nearLeaf = nearLeaf || withinOneOfLeaf(int(row / std::size_t(mD)), int(row % std::size_t(mD)), z);
        }
        any = !mFound.empty();
        return nearLeaf;
    }

    /// Whether a seed lies within 1 voxel of the leaf.
    bool seedNearLeaf() const {
        const int lo = mPad - 1, hi = mD - mPad;  // inclusive
        const std::uint64_t zs = span(lo, hi);
        for (int x = lo; x <= hi; ++x)
            for (int y = lo; y <= hi; ++y)
                if (mRows[rowIndex(x, y)] & zs) return true;
        return false;
    }

    /// The leaf's reached voxels and their closest points (float again: exact).
    void leafValues(ShellLeafValues& out) const {
        out.reached.setOff();
        for (int x = 0; x < kLeafDim; ++x)
            for (int y = 0; y < kLeafDim; ++y) {
                const std::size_t row = rowIndex(x + mPad, y + mPad);
                std::uint64_t bits = (mRows[row] >> mPad) & 0xffu;
                while (bits) {
                    const int z = __builtin_ctzll(bits);
                    bits &= bits - 1;
                    const openvdb::Index o = openvdb::Index((x << 6) | (y << 3) | z);
                    out.reached.setOn(o);
                    const Vec3d& q = mClosest[row * std::size_t(mD) + std::size_t(z + mPad)];
                    out.closest[o] = openvdb::Vec3s(float(q.x()), float(q.y()), float(q.z()));
                }
            }
    }

private:
    struct Found {
        std::size_t index;
        Vec3d closest;
    };

    /// Bits lo .. hi (inclusive) of a row.
    static std::uint64_t span(int lo, int hi) {
        return (hi >= 63 ? ~std::uint64_t(0) : (std::uint64_t(2) << hi) - 1) & ~((std::uint64_t(1) << lo) - 1);
    }

    std::size_t rowIndex(int x, int y) const { return std::size_t(x) * std::size_t(mD) + std::size_t(y); }

    bool withinOneOfLeaf(int x, int y, int z) const {
        const int lo = mPad - 1, hi = mD - mPad + 1;
        return x >= lo && x < hi && y >= lo && y < hi && z >= lo && z < hi;
    }

    /// Copies the seeds of `s` in its local box [lo, hi] (offsets 0 .. 7 in the leaf) into the
    /// block: the leaf mask's 64-bit word x holds (y, z) at bit 8 y + z, so each x of the box
    /// is one word, visited bit by bit (counting the records), those in the box's rows and
    /// columns loaded. Returns the count.
    std::size_t loadOverlap(const SeedLeaf& s, const Coord& lo, const Coord& hi) {
        std::uint64_t yz = 0;
        for (int y = lo.y(); y <= hi.y(); ++y) yz |= span(lo.z(), hi.z()) << (8 * y);
        const Coord shift = s.origin - mLow;
        std::size_t count = 0;
        for (int x = lo.x(); x <= hi.x(); ++x) {
            std::uint64_t word = s.on.getWord<std::uint64_t>(openvdb::Index(x));
            if (!(word & yz)) continue;
            std::size_t k = s.before[std::size_t(x)];  // the seed's record: the word's seeds in order
            for (; word; word &= word - 1, ++k) {
                const int bit = __builtin_ctzll(word);
                if (!((yz >> bit) & 1)) continue;
                const int bx = x + shift.x(), by = (bit >> 3) + shift.y(), bz = (bit & 7) + shift.z();
                const std::size_t row = rowIndex(bx, by);
                mRows[row] |= std::uint64_t(1) << bz;
                mClosest[row * std::size_t(mD) + std::size_t(bz)] = Vec3d(s.seeds[k].closest);
                ++count;
            }
        }
        return count;
    }

    /// The reached voxels among the 27 of (x, y, z) and its neighbours, bit t as mNeighbour,
    /// from the 9 rows around (x, y) (`around`, index 3 (dx + 1) + dy + 1).
    static std::uint32_t neighbourMask(const std::uint64_t (&around)[9], int z) {
        std::uint32_t mask = 0;
        for (int r = 0; r < 9; ++r) mask |= std::uint32_t((around[r] >> (z - 1)) & 7u) << (3 * r);
        return mask & ~(std::uint32_t(1) << 13);
    }

    /// The block index of the nearest of voxel i's reached neighbours' (`reached`, bits as
    /// mNeighbour) closest points to `p` (squared distance in double, strictly below
    /// `reachSquared`, ties to the first in dx, dy, dz order: lowest bit first), or -1.
    int nearestNeighbour(std::size_t i, std::uint32_t reached, const Vec3d& p, double reachSquared) const {
        double best = reachSquared;
        int winner = -1;
        while (reached) {
            const int t = __builtin_ctz(reached);
            reached &= reached - 1;
            const int j = int(std::ptrdiff_t(i) + mNeighbour[std::size_t(t)]);
            const double d2 = (p - mClosest[std::size_t(j)]).lengthSqr();
            const bool nearer = d2 < best;
            best = nearer ? d2 : best;
            winner = nearer ? j : winner;
        }
        return winner;
    }

    /// mA = the reached voxels dilated by one (26 neighbours), on the rows of the block shrunk
    /// by k (bits outside it are masked off by the caller).
    void dilateReached(int k) {
        const int lo = k, hi = mD - k;
        const std::uint64_t* r = mRows.data();
        std::uint64_t* a = mA.data();
        std::uint64_t* b = mB.data();
        for (int x = lo - 1; x < hi + 1; ++x)  // along z
            for (int y = lo - 1; y < hi + 1; ++y) {
                const std::size_t row = rowIndex(x, y);
                b[row] = r[row] | (r[row] << 1) | (r[row] >> 1);
            }
        for (int x = lo - 1; x < hi + 1; ++x)  // along y
            for (int y = lo; y < hi; ++y) {
                const std::size_t row = rowIndex(x, y);
                a[row] = b[row - 1] | b[row] | b[row + 1];
            }
        const std::size_t dx = std::size_t(mD);
        for (int x = lo; x < hi; ++x)  // along x
            for (int y = lo; y < hi; ++y) {
                const std::size_t row = rowIndex(x, y);
                b[row] = a[row - dx] | a[row] | a[row + dx];
            }
        std::swap(mA, mB);
    }

    int mPad, mD;
    Coord mLow;                              ///< global index coordinates of block voxel (0, 0, 0)
    std::vector<Vec3d> mClosest;             ///< local index coordinates (float values), valid where reached
    std::vector<std::uint64_t> mRows, mA, mB;  ///< reached; dilation scratch
    std::array<std::ptrdiff_t, 27> mNeighbour{};
    std::vector<Found> mFound;
};

}  // namespace

std::vector<std::unique_ptr<FloatLeaf>> shellLeaves(
    const std::vector<std::unique_ptr<SeedLeaf>>& seeds, int shells, double reachSquared, const Coord& localOrigin,
    const std::function<std::unique_ptr<FloatLeaf>(const Coord&, const ShellLeafValues&)>& leaf) {
    std::vector<std::unique_ptr<FloatLeaf>> out;
    if (seeds.empty()) return out;
    if (shells > Block::kMaxPad)
        throw UsageError("level set: at most " + std::to_string(Block::kMaxPad) + " shells (a half width of " +
                         std::to_string(Block::kMaxPad + 1) + " voxels), not " + std::to_string(shells));
    // The seed leaves by coarse coordinate (one a leaf), and the leaves the shells can reach:
    // those within `shells` voxels, i.e. ceil(shells / 8) leaves, of a seed leaf.
    openvdb::Int32Tree index(-1);
    {
        openvdb::tree::ValueAccessor<openvdb::Int32Tree> acc(index);
        for (std::size_t g = 0; g < seeds.size(); ++g) acc.setValueOn(seeds[g]->origin >> 3, std::int32_t(g));
    }
    // (the 26-neighbour dilation by r leaves, as a cube of (2 r + 1)^3 around each seed leaf:
    // set directly, a fraction of tools::dilateActiveValues's cost on a tree this small)
    openvdb::MaskTree reach(false);
    {
        const int r = (shells + kLeafDim - 1) / kLeafDim;
        openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(reach);
        for (const auto& s : seeds) {
            const Coord c = s->origin >> 3;
            for (int dx = -r; dx <= r; ++dx)
                for (int dy = -r; dy <= r; ++dy)
                    for (int dz = -r; dz <= r; ++dz) acc.setValueOn(c.offsetBy(dx, dy, dz));
        }
    }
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
