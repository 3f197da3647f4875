#include "vdb/MeshLevelSet.h"

#include "vdb/LeafBuckets.h"
#include "vdb/ShellBlocks.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>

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
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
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
    std::vector<std::unique_ptr<SeedLeaf>> seeds(leafCount);
    struct Nearest {  // the closest point found so far, valid where `reached` is on
        PreparedTriangle::Query query;
        std::uint32_t triangle;  ///< its position in the leaf's bucket
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount), [&](const tbb::blocked_range<std::size_t>& r) {
        throwIfInterrupted(interrupt, "level set");  // the leaves are owned: nothing leaks
        auto sideAcc = side.getConstAccessor();
        std::vector<Nearest> best(FloatLeaf::SIZE);
        std::vector<PreparedTriangle> prepared;
        for (std::size_t g = r.begin(); g != r.end(); ++g) {
            const Coord leafOrigin = buckets.leafOrigins[g];
            const openvdb::CoordBBox leafBox(leafOrigin, leafOrigin.offsetBy(FloatLeaf::DIM - 1));
            FloatLeaf::NodeMaskType reached;
            prepared.clear();
            for (std::size_t i = buckets.start[g]; i < buckets.start[g + 1]; ++i) {
                const std::uint32_t t = buckets.items[i];
                const auto& tri = mesh.triangles[t];
                prepared.emplace_back(seeding.vertex(tri[0]), seeding.vertex(tri[1]), seeding.vertex(tri[2]));
                const PreparedTriangle& triangle = prepared.back();
                openvdb::CoordBBox box = seeding.voxelRange(t);
                box.intersect(leafBox);
                for (int x = box.min().x(); x <= box.max().x(); ++x)
                    for (int y = box.min().y(); y <= box.max().y(); ++y)
                        for (int z = box.min().z(); z <= box.max().z(); ++z) {
                            const Coord ijk(x, y, z);
                            const openvdb::Index offset = FloatLeaf::coordToOffset(ijk);
                            const double bound = reached.isOn(offset) ? best[offset].query.distanceSquared
                                                                      : kSeedRadius * kSeedRadius;
                            const PreparedTriangle::Query q = triangle.query(seeding.local(ijk), bound);
                            if (q.distanceSquared < bound) {
                                best[offset] = {q, std::uint32_t(prepared.size() - 1)};
                                reached.setOn(offset);
                            }
                        }
            }
            auto seedLeaf = std::make_unique<SeedLeaf>();
            seedLeaf->origin = leafOrigin;
            seedLeaf->on = reached;
            for (auto it = reached.beginOn(); it; ++it) {
                const openvdb::Index offset = it.pos();
                const PreparedTriangle::Query& q = best[offset].query;
                const std::uint32_t k = best[offset].triangle;
                const auto& tri = mesh.triangles[buckets.items[buckets.start[g] + k]];
                const PreparedTriangle& triangle = prepared[k];
                const Coord ijk = leafOrigin + FloatLeaf::offsetToLocalCoord(offset);
                const Vec3d p = seeding.local(ijk);
                const Vec3d closest = triangle.point(q);
                const Vec3d towards = p - closest;
                // Sign: the face normal in the interior (exact); on an edge or a corner the vertex
                // normals at the closest point, unless nearly tangent there; else the side field.
                double s = 0;
                if (q.interior) {
                    s = towards.dot(triangle.unitNormal());
                } else if (haveNormals) {
                    Vec3d n(0.0);
                    const double weight[3] = {1 - q.v - q.w, q.v, q.w};
                    for (int j = 0; j < 3; ++j) {
                        const auto& nj = mesh.normals[tri[j]];
                        n += weight[j] * Vec3d(nj.x(), nj.y(), nj.z());
                    }
                    const double along = towards.dot(n);
                    if (along * along >= 0.04 * towards.lengthSqr() * n.lengthSqr()) s = along;
                }
                if (s == 0) s = sideSign.inside(sideAcc.getValue(ijk)) ? -1 : 1;
                const double d = std::sqrt(q.distanceSquared);
                seedLeaf->distance[offset] = float(s < 0 ? -d : d);
                seedLeaf->closest[offset] = openvdb::Vec3s(float(closest.x()), float(closest.y()), float(closest.z()));
            }
            seeds[g] = std::move(seedLeaf);
        }
    });

    // 2. Outwards: ceil(halfWidth - 1) shells (a voxel at distance d < halfWidth has one within
    //    d - shells < 1 of the mesh, a seed, that many voxels towards it), each voxel taking the
    //    nearest of its 26 neighbours' closest points (those of earlier shells only: deterministic),
    //    in padded blocks a leaf (vdb/ShellBlocks).
    // 3. The level set: seeds signed by the mesh, the rest by the side field; |d| >= w off at +-w.
    throwIfInterrupted(interrupt, "level set");
    const int shells = std::max(1, int(std::ceil(halfWidthVoxels - kSeedRadius)));
    const double reachSquared = halfWidthVoxels * halfWidthVoxels;  // farther: off the band anyway
    auto leaves = shellLeaves(seeds, shells, reachSquared, origin, [&](const Coord& leafOrigin, const ShellLeafValues& in) {
        throwIfInterrupted(interrupt, "level set");  // (the leaves are owned: nothing leaks)
        auto leaf = std::make_unique<FloatLeaf>(leafOrigin, w, false);
        const FloatLeaf* sideLeaf = side.tree().probeConstLeaf(leafOrigin);
        const float sideTile = sideLeaf ? 0.0f : side.tree().getValue(leafOrigin);
        for (openvdb::Index offset = 0; offset < FloatLeaf::SIZE; ++offset) {
            const bool inside = sideSign.inside(sideLeaf ? sideLeaf->getValue(offset) : sideTile);
            float v = inside ? -w : w;
            if (in.seeds && in.seeds->on.isOn(offset)) {
                v = float(double(in.seeds->distance[offset]) * voxel);
            } else if (in.reached.isOn(offset)) {
                const Vec3d p = seeding.local(leafOrigin + FloatLeaf::offsetToLocalCoord(offset));
                const double d = (p - Vec3d(in.closest[offset])).length();
                v = float((inside ? -d : d) * voxel);
            }
            if (std::fabs(v) < w) leaf->setValueOn(offset, v);
            else leaf->setValueOff(offset, v > 0 ? w : -w);
        }
        return leaf;
    });
    seeds.clear();
    for (auto& leaf : leaves) tree->addLeaf(leaf.release());
    openvdb::tools::signedFloodFill(*tree);
    openvdb::tools::pruneLevelSet(*tree);
    return grid;
}

}  // namespace aniso
