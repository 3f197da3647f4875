#include "vdb/MeshLevelSet.h"

#include "vdb/LeafBuckets.h"
#include "vdb/SeedBox.h"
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
static_assert(seeds::kLeafVoxels == int(FloatLeaf::SIZE) && seeds::kLeafDim == int(FloatLeaf::DIM),
              "vdb/SeedBox numbers a leaf's voxels as OpenVDB does (offset 64 x + 8 y + z)");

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
            cmin[i] = mOrigin[i] + ceilToInt(double(lo[i]) - kSeedRadius);
            cmax[i] = mOrigin[i] + floorToInt(double(hi[i]) + kSeedRadius);
        }
        return {cmin, cmax};
    }

private:
    // int(std::ceil(x)) and int(std::floor(x)) for x in int range, exactly (the truncation and
    // the comparison are exact): a few instructions, where std::ceil / std::floor are long
    // sequences at the x86-64 baseline (no SSE4.1 roundsd; voxelRange is asked 2.8 times a triangle).
    static int ceilToInt(double x) {
        const int i = int(x);
        return i + (double(i) < x ? 1 : 0);
    }
    static int floorToInt(double x) {
        const int i = int(x);
        return i - (x < double(i) ? 1 : 0);
    }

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
    // Each triangle's voxelRange is asked twice (here and per leaf below) rather than kept: an
    // array of them (24 B a triangle) raised the peak of a 933,000-triangle frame by 7 MiB.
    const seeds::SeedBoxFunction seedBox = seeds::fastestSeedBox();  // AVX2 where it runs: the same bits
    const LeafBuckets buckets = bucketByLeaf(mesh.triangles.size(), [&](std::size_t t) { return seeding.voxelRange(t); });
    const std::size_t leafCount = buckets.leafCount();
    std::vector<std::unique_ptr<SeedLeaf>> seeds(leafCount);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leafCount), [&](const tbb::blocked_range<std::size_t>& r) {
        throwIfInterrupted(interrupt, "level set");  // the leaves are owned: nothing leaks
        auto sideAcc = side.getConstAccessor();
        auto best = std::make_unique<seeds::SeedLeafBest>();
        std::vector<seeds::PreparedTriangle> prepared;
        for (std::size_t g = r.begin(); g != r.end(); ++g) {
            const Coord leafOrigin = buckets.leafOrigins[g];
            const openvdb::CoordBBox leafBox(leafOrigin, leafOrigin.offsetBy(FloatLeaf::DIM - 1));
            const Vec3d leafLocal = seeding.local(leafOrigin);
            best->reset(kSeedRadius * kSeedRadius);
            prepared.clear();
            for (std::size_t i = buckets.start[g]; i < buckets.start[g + 1]; ++i) {
                const std::uint32_t t = buckets.items[i];
                const auto& tri = mesh.triangles[t];
                const Vec3d a = seeding.vertex(tri[0]), b = seeding.vertex(tri[1]), c = seeding.vertex(tri[2]);
                prepared.push_back(seeds::prepareTriangle(a.asPointer(), b.asPointer(), c.asPointer()));
                openvdb::CoordBBox box = seeding.voxelRange(t);
                box.intersect(leafBox);
                seeds::SeedBox local{{leafLocal.x(), leafLocal.y(), leafLocal.z()}, {}, {}};
                for (int k = 0; k < 3; ++k) {
                    local.lo[k] = box.min()[k] - leafOrigin[k];
                    local.hi[k] = box.max()[k] - leafOrigin[k];
                }
                seedBox(prepared.back(), std::uint32_t(prepared.size() - 1), local, *best);
            }
            auto seedLeaf = std::make_unique<SeedLeaf>();
            seedLeaf->origin = leafOrigin;
            std::size_t seedCount = 0;
            for (openvdb::Index offset = 0; offset < FloatLeaf::SIZE; ++offset)
                seedCount += best->distanceSquared[offset] < kSeedRadius * kSeedRadius ? 1 : 0;
            seedLeaf->seeds.reserve(seedCount);
            for (openvdb::Index offset = 0; offset < FloatLeaf::SIZE; ++offset) {
                if (!(best->distanceSquared[offset] < kSeedRadius * kSeedRadius)) continue;
                const std::uint32_t k = best->triangle[offset];
                const auto& tri = mesh.triangles[buckets.items[buckets.start[g] + k]];
                const seeds::PreparedTriangle& triangle = prepared[k];
                const double qv = best->v[offset], qw = best->w[offset];
                const Coord ijk = leafOrigin + FloatLeaf::offsetToLocalCoord(offset);
                const Vec3d p = seeding.local(ijk);
                const Vec3d closest = Vec3d(triangle.a) + qv * Vec3d(triangle.ab) + qw * Vec3d(triangle.ac);
                const Vec3d towards = p - closest;
                // Sign: the face normal in the interior (exact); on an edge or a corner the vertex
                // normals at the closest point, unless nearly tangent there; else the side field.
                double s = 0;
                if (best->interior[offset]) {
                    s = towards.dot(Vec3d(triangle.normal));
                } else if (haveNormals) {
                    Vec3d n(0.0);
                    const double weight[3] = {1 - qv - qw, qv, qw};
                    for (int j = 0; j < 3; ++j) {
                        const auto& nj = mesh.normals[tri[j]];
                        n += weight[j] * Vec3d(nj.x(), nj.y(), nj.z());
                    }
                    const double along = towards.dot(n);
                    if (along * along >= 0.04 * towards.lengthSqr() * n.lengthSqr()) s = along;
                }
                if (s == 0) s = sideSign.inside(sideAcc.getValue(ijk)) ? -1 : 1;
                const double d = std::sqrt(best->distanceSquared[offset]);
                seedLeaf->append(offset, openvdb::Vec3s(float(closest.x()), float(closest.y()), float(closest.z())),
                                 float(s < 0 ? -d : d));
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
        // (every value is written below: the buffer is not filled first)
        auto leaf = std::make_unique<FloatLeaf>(openvdb::PartialCreate(), leafOrigin, w, false);
        leaf->buffer().allocate();
        const FloatLeaf* sideLeaf = side.tree().probeConstLeaf(leafOrigin);
        const float* sideValues = sideLeaf ? sideLeaf->buffer().data() : nullptr;
        const float sideTile = sideLeaf ? 0.0f : side.tree().getValue(leafOrigin);
        float* values = leaf->buffer().data();  // written directly, the mask set once
        FloatLeaf::NodeMaskType active;
        // The voxel's value as the band defines it (inactive ones at +-w by their sign).
        const auto seedValue = [&](const SeedLeaf::Seed& seed) { return float(double(seed.distance) * voxel); };
        const auto valueAt = [&](openvdb::Index offset) {  // (not a seed's)
            const bool inside = sideSign.inside(sideValues ? sideValues[offset] : sideTile);
            if (!in.reached.isOn(offset)) return inside ? -w : w;
            const Vec3d p = seeding.local(leafOrigin + FloatLeaf::offsetToLocalCoord(offset));
            const double d = (p - Vec3d(in.closest[offset])).length();
            return float((inside ? -d : d) * voxel);
        };
        // Only the seeds and the reached voxels can be active (|value| < w).
        FloatLeaf::NodeMaskType candidates = in.reached;
        if (in.seeds) candidates |= in.seeds->on;
        std::size_t seed = 0;  // the seeds' records, in the same ascending order
        for (auto it = candidates.beginOn(); it; ++it) {
            const bool isSeed = in.seeds && in.seeds->on.isOn(it.pos());
            const float v = isSeed ? seedValue(in.seeds->seeds[seed++]) : valueAt(it.pos());
            if (std::fabs(v) < w) {
                values[it.pos()] = v;
                active.setOn(it.pos());
            }
        }
        // The inactive values: what tools::signedFloodFill gives a leaf (so it runs from the
        // internal nodes up, minLevel 1): the sign of the last active voxel before, in its scan.
        if (active.isOff()) {
            const float v0 = in.seeds && in.seeds->on.isOn(0) ? seedValue(in.seeds->at(0)) : valueAt(0);
            std::fill(values, values + FloatLeaf::SIZE, v0 > 0 ? w : -w);
        } else {
            bool xInside = values[active.findFirstOn()] < 0;
            for (openvdb::Index x = 0; x < 8; ++x) {
                const openvdb::Index x00 = x << 6;
                if (active.isOn(x00)) xInside = values[x00] < 0;
                bool yInside = xInside;
                for (openvdb::Index y = 0; y < 8; ++y) {
                    const openvdb::Index xy0 = x00 + (y << 3);
                    if (active.isOn(xy0)) yInside = values[xy0] < 0;
                    bool zInside = yInside;
                    for (openvdb::Index xyz = xy0; xyz < xy0 + 8; ++xyz) {
                        if (active.isOn(xyz)) {
                            zInside = values[xyz] < 0;
                        } else {
                            values[xyz] = zInside ? -w : w;
                        }
                    }
                }
            }
        }
        leaf->setValueMask(active);
        return leaf;
    });
    seeds.clear();
    for (auto& leaf : leaves) tree->addLeaf(leaf.release());
    openvdb::tools::signedFloodFill(*tree, true, 1, /*minLevel: the leaves are filled above*/ 1);
    openvdb::tools::pruneLevelSet(*tree);
    return grid;
}

}  // namespace aniso
