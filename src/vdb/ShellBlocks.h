// The outward shells of the mesh's level set (vdb/MeshLevelSet), leaf by leaf in padded dense
// blocks: a leaf plus `shells` voxels of border copied from the seeds into a small array, so
// the vector distance transform's 26-neighbour reads are array indexing, not tree lookups.
#pragma once

#include <openvdb/openvdb.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace aniso {

/// The seeds of one 8^3 leaf: the voxels within 1 voxel of the mesh with their exact closest
/// point, one 16 B record a seed in ascending offset order (a leaf holds ~100 seeds of its 512
/// voxels: 16 B a voxel, written once into fresh memory, was most of the level set's cache
/// misses and page faults).
struct SeedLeaf {
    struct Seed {
        openvdb::Vec3s closest;  ///< closest point on the mesh, local index coordinates (voxels)
        float distance;          ///< signed distance to the mesh, voxels (negative inside)
    };
    openvdb::Coord origin;                  ///< global index coordinates, multiple of 8
    openvdb::util::NodeMask<3> on;          ///< the seeds, offsets as openvdb leaves number them
    std::vector<Seed> seeds;                ///< one a voxel of `on`, by ascending offset
    std::array<std::uint16_t, 8> before{};  ///< the seeds in the mask's words below word x

    /// Adds the seed at `offset`, above every offset added before.
    void append(openvdb::Index offset, const openvdb::Vec3s& closest, float distance) {
        on.setOn(offset);
        seeds.push_back({closest, distance});
        for (openvdb::Index x = (offset >> 6) + 1; x < 8; ++x) ++before[x];
    }
    /// The seed at `offset` (where on.isOn(offset)).
    const Seed& at(openvdb::Index offset) const {
        const std::uint64_t below = on.getWord<std::uint64_t>(offset >> 6) & ((std::uint64_t(1) << (offset & 63)) - 1);
        return seeds[before[offset >> 6] + std::size_t(__builtin_popcountll(below))];
    }
};

/// What one leaf of the level set receives from its block.
struct ShellLeafValues {
    openvdb::util::NodeMask<3> reached;  ///< voxels with a closest point (seeds and shells)
    openvdb::Vec3s closest[512];         ///< where reached and not a seed: the nearest closest point
    const SeedLeaf* seeds = nullptr;     ///< the leaf's own seeds (null if it has none)
};

/// The vector distance transform of `shells` outward shells from the seeds, for every leaf
/// that the transform's frontier reaches, computed leaf by leaf (TBB) in blocks of
/// (8 + 2 shells)^3 voxels. Shell k gives every voxel not yet reached the nearest (squared
/// distance to its local coordinates, strictly below `reachSquared`, ties to the first in
/// dx, dy, dz order) of the closest points its 26 neighbours held after shell k - 1.
///
/// `leaf(values)` is called once for each leaf (origin `values` for the SeedLeaf origins and
/// every leaf within the frontier's reach: the leaves the seeds' leaves and the voxels next to
/// shells 0 .. shells - 1 meet), possibly from several threads, and returns the leaf of the
/// level set for it; the leaves are returned in tree order, the same for any thread count.
/// Local index coordinates are global ones minus `localOrigin` (voxel units, exact in double).
/// Throws UsageError for more than 28 shells (a block row along z is one 64-bit word).
std::vector<std::unique_ptr<openvdb::FloatTree::LeafNodeType>> shellLeaves(
    const std::vector<std::unique_ptr<SeedLeaf>>& seeds, int shells, double reachSquared,
    const openvdb::Coord& localOrigin,
    const std::function<std::unique_ptr<openvdb::FloatTree::LeafNodeType>(const openvdb::Coord&, const ShellLeafValues&)>&
        leaf);

}  // namespace aniso
