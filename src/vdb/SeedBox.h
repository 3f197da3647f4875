// The seeds of the narrow-band level set (vdb/MeshLevelSet.cc, step 1): the exact closest point
// on one triangle for every voxel of a box inside one 8^3-voxel leaf, kept where it is nearer
// than the voxel's best so far (Ericson, "Real-Time Collision Detection", 2005, 5.1.5, the
// squared distance from the dot products).
//
// Two versions with the same double operations in the same order, so the same bits (no fused
// multiply-add: both files are built with -ffp-contract=off): scalar, a voxel at a time
// (SeedBox.cc, any target), and AVX2, 4 voxels an instruction, every Voronoi region of the
// triangle computed and chosen by masks in the scalar version's priority order (SeedBoxAvx2.cc,
// built with -mavx2, called only on processors that have it). Plain types only: no inline
// function of another library (Eigen, OpenVDB) is compiled with AVX2 and shared by the linker.
#pragma once

#include <cstdint>

namespace aniso::seeds {

constexpr int kLeafDim = 8;                                     ///< voxels a side of a leaf
constexpr int kLeafVoxels = kLeafDim * kLeafDim * kLeafDim;     ///< offset = 64 x + 8 y + z

/// Triangle abc prepared for many closest-point queries (local index coordinates, voxels).
struct PreparedTriangle {
    double a[3], ab[3], ac[3];  ///< a, b - a, c - a
    double normal[3];           ///< (b - a) x (c - a) normalised; 0 if degenerate
    double abab, abac, acac;    ///< the dot products of ab and ac
    bool hasNormal;
};
/// As OpenVDB's Vec3d would compute it (the dot and cross products in their order).
PreparedTriangle prepareTriangle(const double a[3], const double b[3], const double c[3]);

/// The closest point found so far for each voxel of one leaf: reached where distanceSquared is
/// below the bound it was reset to (voxels^2). The first triangle in call order wins a tie.
/// (3 voxels of padding after each array: the AVX2 version reads and writes rows of 4.)
struct SeedLeafBest {
    static constexpr int kSize = kLeafVoxels + 3;
    double distanceSquared[kSize];
    double v[kSize], w[kSize];     ///< the closest point a + v (b - a) + w (c - a)
    std::uint32_t triangle[kSize];  ///< the caller's number of that triangle
    bool interior[kSize];           ///< inside the triangle, not on an edge or a corner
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

/// For every voxel of `box`: the closest point on `t` where nearer than best's (strictly), with
/// `triangle` as its number.
void seedBoxScalar(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best);
/// The same, bit for bit, 4 voxels an instruction: call only where seedBoxAvx2Runs().
void seedBoxAvx2(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best);
/// True when the AVX2 version is built and this processor executes it.
bool seedBoxAvx2Runs();

}  // namespace aniso::seeds
