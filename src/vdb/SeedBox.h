// The seeds of the narrow-band level set (vdb/MeshLevelSet.cc, step 1): the exact closest point
// on one triangle for every voxel of a box inside one 8^3-voxel leaf, kept where it is nearer
// than the voxel's best so far (Ericson, "Real-Time Collision Detection", 2005, 5.1.5, the
// squared distance from the dot products). Plain types only: no OpenVDB here.
#pragma once

#include <cstdint>

namespace aniso::seeds {

constexpr int kLeafDim = 8;                                  ///< voxels a side of a leaf
constexpr int kLeafVoxels = kLeafDim * kLeafDim * kLeafDim;  ///< offset = 64 x + 8 y + z

/// Triangle abc prepared for many closest-point queries (local index coordinates, voxels).
struct PreparedTriangle {
    double a[3], ab[3], ac[3];  ///< a, b - a, c - a
    double normal[3];           ///< (b - a) x (c - a) normalised; 0 if degenerate
    double abab, abac, acac;    ///< the dot products of ab and ac
    bool hasNormal;
};
/// As OpenVDB's Vec3d computes it (the dot and cross products in its order).
PreparedTriangle prepareTriangle(const double a[3], const double b[3], const double c[3]);

/// The closest point found so far for each voxel of one leaf, in arrays by offset: reached where
/// distanceSquared is below the bound it was reset to (voxels^2).
struct SeedLeafBest {
    double distanceSquared[kLeafVoxels];
    double v[kLeafVoxels], w[kLeafVoxels];  ///< the closest point a + v (b - a) + w (c - a)
    std::uint32_t triangle[kLeafVoxels];    ///< the caller's number of that triangle
    bool interior[kLeafVoxels];             ///< inside the triangle, not on an edge or a corner
    void reset(double boundSquared) {
        for (double& d : distanceSquared) d = boundSquared;
    }
};

/// The voxels of one leaf a triangle is asked for: leaf-local x, y, z in lo .. hi (inclusive,
/// 0 .. 7), at local index coordinates origin + (x, y, z).
struct SeedBox {
    double origin[3];
    int lo[3], hi[3];
};

/// For every voxel of `box`: the closest point on `t`, with `triangle` as its number, where
/// strictly nearer than best's (so over several calls the first nearest triangle wins a tie).
/// The plane's distance alone rejects most voxels (the squared distance to the plane is not
/// below the bound): the rest take Ericson's Voronoi regions in his order.
void seedBox(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best);

/// seedBox's versions, all giving the same bits: a voxel at a time in plain double arithmetic,
/// and four voxels at a time in AVX2 (SeedBoxAvx2.cc, masks in place of the branches).
using SeedBoxFunction = void (*)(const PreparedTriangle&, std::uint32_t, const SeedBox&, SeedLeafBest&);
void seedBoxScalar(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best);
/// The AVX2 version where this build has it and this processor runs it, else nullptr.
SeedBoxFunction seedBoxAvx2IfRuns();
/// The fastest version this processor runs (asked once: seedBox calls it through this).
SeedBoxFunction fastestSeedBox();

}  // namespace aniso::seeds
