#include "vdb/MeshLevelSet.h"

#include "vdb/LeafBuckets.h"

#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace aniso {

namespace {

using openvdb::Coord;
using openvdb::Vec3d;
using CpTree = openvdb::Vec3STree;  // closest point on the mesh, local index coordinates
using CpLeaf = CpTree::LeafNodeType;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using MaskLeaf = openvdb::MaskTree::LeafNodeType;
constexpr double kSeedRadius = 1.0;  // voxels: seeds take their closest point from the triangles

/// Triangle abc prepared for many closest-point queries (Ericson, "Real-Time Collision
/// Detection", 2005, 5.1.5, with the squared distance from the dot products: two dot products
/// and the plane's distance a query). Safe on degenerate triangles.
class PreparedTriangle {
public:
    struct Query {
        double distanceSquared;
        double v, w;    ///< the closest point a + v (b - a) + w (c - a)
        bool interior;  ///< inside the triangle, not on an edge or a corner
    };

    PreparedTriangle(const Vec3d& a, const Vec3d& b, const Vec3d& c)
        : mA(a), mAB(b - a), mAC(c - a), mNormal(mAB.cross(mAC)), mABAB(mAB.dot(mAB)), mABAC(mAB.dot(mAC)),
          mACAC(mAC.dot(mAC)) {
        const double length = mNormal.length();
        mHasNormal = length > 0;
        if (mHasNormal) mNormal /= length;
    }

    const Vec3d& unitNormal() const { return mNormal; }  ///< (b - a) x (c - a), normalised; 0 if degenerate
    Vec3d point(const Query& q) const { return mA + q.v * mAB + q.w * mAC; }

    /// The closest point to p, unless the plane alone shows it is not nearer than `bound`
    /// (squared distance; then distanceSquared = bound).
    Query query(const Vec3d& p, double bound) const {
        const Vec3d ap = p - mA;
        const double h = mHasNormal ? mNormal.dot(ap) : 0.0;
        if (h * h >= bound) return {bound, 0, 0, false};
        const double d1 = mAB.dot(ap), d2 = mAC.dot(ap), ap2 = ap.lengthSqr();
        if (d1 <= 0 && d2 <= 0) return {ap2, 0, 0, false};
        const double d3 = d1 - mABAB, d4 = d2 - mABAC;
        if (d3 >= 0 && d4 <= d3) return {clamp(ap2 - 2 * d1 + mABAB), 1, 0, false};
        const double vc = d1 * d4 - d3 * d2;
        if (vc <= 0 && d1 >= 0 && d3 <= 0) {
            const double v = mABAB > 0 ? d1 / mABAB : 0.0;
            return {clamp(ap2 - 2 * v * d1 + v * v * mABAB), v, 0, false};
        }
        const double d5 = d1 - mABAC, d6 = d2 - mACAC;
        if (d6 >= 0 && d5 <= d6) return {clamp(ap2 - 2 * d2 + mACAC), 0, 1, false};
        const double vb = d5 * d2 - d1 * d6;
        if (vb <= 0 && d2 >= 0 && d6 <= 0) {
            const double w = mACAC > 0 ? d2 / mACAC : 0.0;
            return {clamp(ap2 - 2 * w * d2 + w * w * mACAC), 0, w, false};
        }
        const double va = d3 * d6 - d5 * d4;
        if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {  // edge bc: b + w (c - b)
            const double bc2 = (d4 - d3) + (d5 - d6), w = bc2 > 0 ? (d4 - d3) / bc2 : 0.0;
            const double bp2 = ap2 - 2 * d1 + mABAB;
            return {clamp(bp2 - 2 * w * (d4 - d3) + w * w * bc2), 1 - w, w, false};
        }
        const double sum = va + vb + vc;
        if (!(sum > 0) || !mHasNormal) return {ap2, 0, 0, false};
        return {h * h, vb / sum, vc / sum, true};
    }

private:
    static double clamp(double d2) { return d2 > 0 ? d2 : 0.0; }
    Vec3d mA, mAB, mAC, mNormal;
    double mABAB, mABAC, mACAC;
    bool mHasNormal = false;
};

class Seeding {
public:
    Seeding(const TriangleMesh& mesh, const Coord& origin) : mMesh(mesh), mOrigin(origin) {}

    Vec3d vertex(std::uint32_t v) const {
        const auto& p = mMesh.vertices[v];
        return Vec3d(p.x(), p.y(), p.z());
    }
    /// Local index coordinates (voxel units, relative to the origin) of voxel g.
    Vec3d local(const Coord& g) const {
        return Vec3d(double(std::int64_t(g.x()) - mOrigin.x()), double(std::int64_t(g.y()) - mOrigin.y()),
                     double(std::int64_t(g.z()) - mOrigin.z()));
    }
    /// The voxels within kSeedRadius of triangle t's bounding box (global index coordinates).
    openvdb::CoordBBox voxelRange(std::size_t t) const {
        const auto& tri = mMesh.triangles[t];
        const auto& a = mMesh.vertices[tri[0]];
        const auto& b = mMesh.vertices[tri[1]];
        const auto& c = mMesh.vertices[tri[2]];
        const Eigen::Vector3f lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
        Coord cmin, cmax;
        for (int i = 0; i < 3; ++i) {
            cmin[i] = mOrigin[i] + int(std::ceil(double(lo[i]) - kSeedRadius));
            cmax[i] = mOrigin[i] + int(std::floor(double(hi[i]) + kSeedRadius));
        }
        return {cmin, cmax};
    }

private:
    const TriangleMesh& mMesh;
    Coord mOrigin;
};

/// Inside by the field the mesh came from: side > iso for a fog volume, side < iso for a level set.
struct SideSign {
    bool levelSet;
    float iso;
    bool inside(float v) const { return levelSet ? v < iso : v > iso; }
};

/// The nearest of the closest points held by the 26 neighbours of voxel l (local coordinates
/// in the middle leaf of `around`, 3 x 3 x 3 leaves, null where none) to p, if nearer than
/// sqrt(bound). Returns false when none is.
bool nearestOfNeighbours(const CpLeaf* const around[27], const Coord& l, const Vec3d& p, double bound,
                         openvdb::Vec3s& nearest) {
    const bool interior = l.x() > 0 && l.x() < 7 && l.y() > 0 && l.y() < 7 && l.z() > 0 && l.z() < 7;
    const CpLeaf* middle = around[13];
    const int centre = int(CpLeaf::coordToOffset(l));
    double best = bound;
    bool found = false;
    for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz) {
                const CpLeaf* leaf = middle;
                int o = centre + 64 * dx + 8 * dy + dz;
                if (!interior) {
                    const int x = l.x() + dx, y = l.y() + dy, z = l.z() + dz;
                    leaf = around[((x + 8) >> 3) * 9 + ((y + 8) >> 3) * 3 + ((z + 8) >> 3)];
                    if (!leaf) continue;
                    o = ((x & 7) << 6) | ((y & 7) << 3) | (z & 7);
                }
                if (!leaf->isValueOn(openvdb::Index(o))) continue;  // (the voxel itself is off)
                const openvdb::Vec3s& q = leaf->getValue(openvdb::Index(o));
                const double d2 = (p - Vec3d(q)).lengthSqr();
                if (d2 < best) {
                    best = d2;
                    nearest = q;
                    found = true;
                }
            }
    return found;
}

}  // namespace

openvdb::FloatGrid::Ptr meshToSurfaceLevelSet(const TriangleMesh& mesh, const Coord& origin, const openvdb::FloatGrid& side,
                                              double isoValue, double halfWidthVoxels, const InterruptQuery* interrupt) {
    const double voxel = side.voxelSize()[0];
    const float w = float(voxel * halfWidthVoxels);
    auto tree = std::make_shared<openvdb::FloatTree>(w);
    auto grid = openvdb::FloatGrid::create(tree);
    grid->setTransform(side.transform().copy());
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName("surface");
    if (mesh.triangles.empty()) return grid;

    const Seeding seeding(mesh, origin);
    const SideSign sideSign{side.getGridClass() == openvdb::GRID_LEVEL_SET, float(isoValue)};
    const bool haveNormals = mesh.normals.size() == mesh.vertices.size();

    // 1. Seeds: the exact closest point on the mesh for every voxel within kSeedRadius of it,
    //    each leaf from the triangles whose range meets it, with the signed distance (voxels).
    const LeafBuckets buckets = bucketByLeaf(mesh.triangles.size(), [&](std::size_t t) { return seeding.voxelRange(t); });
    const std::size_t leafCount = buckets.leafCount();
    std::vector<std::unique_ptr<CpLeaf>> cpLeaves(leafCount);
    std::vector<std::unique_ptr<FloatLeaf>> seedLeaves(leafCount);
    struct Nearest {  // the closest point found so far, valid where `reached` is on
        PreparedTriangle::Query query;
        std::uint32_t triangle;
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount), [&](const tbb::blocked_range<std::size_t>& r) {
        throwIfInterrupted(interrupt, "level set");  // the leaves are owned: nothing leaks
        auto sideAcc = side.getConstAccessor();
        std::vector<Nearest> best(FloatLeaf::SIZE);
        for (std::size_t g = r.begin(); g != r.end(); ++g) {
            const Coord leafOrigin = buckets.leafOrigins[g];
            const openvdb::CoordBBox leafBox(leafOrigin, leafOrigin.offsetBy(FloatLeaf::DIM - 1));
            FloatLeaf::NodeMaskType reached;
            for (std::size_t i = buckets.start[g]; i < buckets.start[g + 1]; ++i) {
                const std::uint32_t t = buckets.items[i];
                const auto& tri = mesh.triangles[t];
                const PreparedTriangle prepared(seeding.vertex(tri[0]), seeding.vertex(tri[1]), seeding.vertex(tri[2]));
                openvdb::CoordBBox box = seeding.voxelRange(t);
                box.intersect(leafBox);
                for (int x = box.min().x(); x <= box.max().x(); ++x)
                    for (int y = box.min().y(); y <= box.max().y(); ++y)
                        for (int z = box.min().z(); z <= box.max().z(); ++z) {
                            const Coord ijk(x, y, z);
                            const openvdb::Index offset = FloatLeaf::coordToOffset(ijk);
                            const double bound = reached.isOn(offset) ? best[offset].query.distanceSquared
                                                                      : kSeedRadius * kSeedRadius;
                            const PreparedTriangle::Query q = prepared.query(seeding.local(ijk), bound);
                            if (q.distanceSquared < bound) {
                                best[offset] = {q, t};
                                reached.setOn(offset);
                            }
                        }
            }
            auto cpLeaf = std::make_unique<CpLeaf>(leafOrigin, openvdb::Vec3s(0.0f), false);
            auto seedLeaf = std::make_unique<FloatLeaf>(leafOrigin, 0.0f, false);
            for (auto it = reached.beginOn(); it; ++it) {
                const openvdb::Index offset = it.pos();
                const PreparedTriangle::Query& q = best[offset].query;
                const auto& tri = mesh.triangles[best[offset].triangle];
                const PreparedTriangle prepared(seeding.vertex(tri[0]), seeding.vertex(tri[1]), seeding.vertex(tri[2]));
                const Coord ijk = cpLeaf->offsetToGlobalCoord(offset);
                const Vec3d p = seeding.local(ijk);
                const Vec3d closest = prepared.point(q);
                const Vec3d towards = p - closest;
                // Sign: the face normal in the interior (exact); on an edge or a corner the vertex
                // normals at the closest point, unless nearly tangent there; else the side field.
                double s = 0;
                if (q.interior) {
                    s = towards.dot(prepared.unitNormal());
                } else if (haveNormals) {
                    Vec3d n(0.0);
                    const double weight[3] = {1 - q.v - q.w, q.v, q.w};
                    for (int k = 0; k < 3; ++k) {
                        const auto& nk = mesh.normals[tri[k]];
                        n += weight[k] * Vec3d(nk.x(), nk.y(), nk.z());
                    }
                    const double along = towards.dot(n);
                    if (along * along >= 0.04 * towards.lengthSqr() * n.lengthSqr()) s = along;
                }
                if (s == 0) s = sideSign.inside(sideAcc.getValue(ijk)) ? -1 : 1;
                const double d = std::sqrt(q.distanceSquared);
                seedLeaf->setValueOn(offset, float(s < 0 ? -d : d));
                cpLeaf->setValueOn(offset, openvdb::Vec3s(float(closest.x()), float(closest.y()), float(closest.z())));
            }
            cpLeaves[g] = std::move(cpLeaf);
            seedLeaves[g] = std::move(seedLeaf);
        }
    });
    CpTree cpTree(openvdb::Vec3s(0.0f));
    openvdb::FloatTree seedTree(0.0f);
    for (std::size_t g = 0; g < leafCount; ++g) {
        cpTree.addLeaf(cpLeaves[g].release());
        seedTree.addLeaf(seedLeaves[g].release());
    }

    // 2. Outwards: ceil(halfWidth - 1) shells (a voxel at distance d < halfWidth has one within
    //    d - shells < 1 of the mesh, a seed, that many voxels towards it), each voxel taking the
    //    nearest of its 26 neighbours' closest points (those of earlier shells only: deterministic).
    const int shells = std::max(1, int(std::ceil(halfWidthVoxels - kSeedRadius)));
    const double reachSquared = halfWidthVoxels * halfWidthVoxels;  // farther: off the band anyway
    // Only the voxels next to the shell before (its frontier) can change; the others keep
    // what their neighbours offered them before.
    auto frontier = std::make_unique<openvdb::MaskTree>(cpTree, false, openvdb::TopologyCopy());
    for (int shell = 0; shell < shells; ++shell) {
        throwIfInterrupted(interrupt, "level set");
        openvdb::MaskTree open(*frontier);
        openvdb::tools::dilateActiveValues(open, 1, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
        for (auto it = open.cbeginLeaf(); it; ++it) cpTree.touchLeaf(it->origin());
        openvdb::tree::LeafManager<const openvdb::MaskTree> openLeaves(open);
        std::vector<std::unique_ptr<MaskLeaf>> filled(openLeaves.leafCount());  // this shell's voxels
        std::vector<std::vector<std::pair<openvdb::Index, openvdb::Vec3s>>> found(openLeaves.leafCount());
        openLeaves.foreach([&](const MaskLeaf& openLeaf, std::size_t n) {
            openvdb::tree::ValueAccessor<const CpTree> acc(cpTree);
            const CpLeaf* around[27];
            for (int i = 0; i < 27; ++i)
                around[i] = acc.probeConstLeaf(openLeaf.origin().offsetBy(8 * (i / 9 - 1), 8 * (i / 3 % 3 - 1), 8 * (i % 3 - 1)));
            const CpLeaf& leaf = *around[13];
            const auto candidates = openLeaf.getValueMask() & !leaf.getValueMask();
            openvdb::Vec3s nearest;
            for (auto it = candidates.beginOn(); it; ++it) {
                const Coord l = CpLeaf::offsetToLocalCoord(it.pos());
                if (nearestOfNeighbours(around, l, seeding.local(leaf.origin() + l), reachSquared, nearest))
                    found[n].emplace_back(it.pos(), nearest);
            }
        });
        tbb::parallel_for(std::size_t(0), openLeaves.leafCount(), [&](std::size_t n) {
            if (found[n].empty()) return;
            CpLeaf* leaf = cpTree.probeLeaf(openLeaves.leaf(n).origin());
            filled[n] = std::make_unique<MaskLeaf>(leaf->origin(), false);
            for (const auto& [offset, q] : found[n]) {
                leaf->setValueOn(offset, q);
                filled[n]->setValueOn(offset);
            }
        });
        frontier = std::make_unique<openvdb::MaskTree>(false);
        for (auto& f : filled)
            if (f) frontier->addLeaf(f.release());
    }

    // 3. The level set: seeds signed by the mesh, the rest by the side field; |d| >= w off at +-w.
    tree->topologyUnion(cpTree);
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(*tree);
    leaves.foreach([&](FloatLeaf& leaf, std::size_t) {
        const CpLeaf* cpLeaf = cpTree.probeConstLeaf(leaf.origin());
        const FloatLeaf* seedLeaf = seedTree.probeConstLeaf(leaf.origin());
        const FloatLeaf* sideLeaf = side.tree().probeConstLeaf(leaf.origin());
        const float sideTile = sideLeaf ? 0.0f : side.tree().getValue(leaf.origin());
        for (openvdb::Index offset = 0; offset < FloatLeaf::SIZE; ++offset) {
            const bool inside = sideSign.inside(sideLeaf ? sideLeaf->getValue(offset) : sideTile);
            float v = inside ? -w : w;
            if (seedLeaf && seedLeaf->isValueOn(offset)) {
                v = float(double(seedLeaf->getValue(offset)) * voxel);
            } else if (cpLeaf && cpLeaf->isValueOn(offset)) {
                const double d = (seeding.local(leaf.offsetToGlobalCoord(offset)) - Vec3d(cpLeaf->getValue(offset))).length();
                v = float((inside ? -d : d) * voxel);
            }
            if (std::fabs(v) < w) leaf.setValueOn(offset, v);
            else leaf.setValueOff(offset, v > 0 ? w : -w);
        }
    });
    openvdb::tools::signedFloodFill(*tree);
    openvdb::tools::pruneLevelSet(*tree);
    return grid;
}

}  // namespace aniso
